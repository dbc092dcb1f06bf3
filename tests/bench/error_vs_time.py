#!/usr/bin/env python3
"""Image error against time on scenes/cornell.yaml, for every way apm-engine renders it.

Each configuration is rendered at growing budgets; every point is one warm render's
whole-process wall time (an untimed render of each configuration's first budget runs
first, so that PoCL's kernel compilation is cached) and its relMSE and mean HDR-FLIP
against the engine's own unbiased reference (`--mode reference`, 1024 spp by default,
seed 1000, cached under the output folder by a hash of the engine (its version, binary
and kernels), the scene and its settings). The reference's own noise,
mean(var / (r^2 + 0.01)) over its variance layer, is printed and subtracted from the
relMSE figures.

    .venv/bin/python tests/bench/error_vs_time.py --png out/error_vs_time.png

Not part of CI: it takes about 15 minutes on 2 cores (the reference alone about 2).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from apm.metrics import mean_flip, read_layer, read_rgb, relative_mse  # noqa: E402
from apm.identity import engine_identity  # noqa: E402

ENGINE = ROOT / "build" / "engine" / "apm-engine"
DIRECT = ["--set", "indirect=direct"]  # explicit: the paper's estimate, whatever the default
FINAL_GATHER = ["--set", "indirect=final_gather"]
CACHE = FINAL_GATHER + ["--set", "final_gather.cache=true"]


def budgets(scale: float, adaptive: bool) -> list[str]:
    """The scene's photon budgets times `scale` (coarse budgets in adaptive mode)."""
    if adaptive:
        return ["--set", f"adaptive.caustic={int(5000 * scale)}",
                "--set", f"adaptive.global={int(100000 * scale)}"]
    return ["--set", f"photons.caustic={int(25000 * scale)}",
            "--set", f"photons.global={int(500000 * scale)}"]


# name -> list of (label, extra args); each list is one line of the chart.
CONFIGS = {
    "reference (path tracer)": [
        (f"{spp} spp", ["--mode", "reference", "--set", f"sampling.spp={spp}"])
        for spp in (4, 16, 64, 256)],
    "conventional": [
        (f"{s}x photons", ["--mode", "conventional"] + DIRECT + budgets(s, False))
        for s in (0.25, 1, 4)],
    "adaptive": [
        (f"{s}x photons", ["--mode", "adaptive"] + DIRECT + budgets(s, True))
        for s in (1, 4, 16)],
    "adaptive + final gather": [
        (f"1x photons, {rays} rays",
         ["--mode", "adaptive", "--set", f"final_gather.rays={rays}"] + FINAL_GATHER
         + budgets(1, True))
        for rays in (16, 64)],
    "adaptive + cache": [
        (f"{s}x photons, {rays} rays",
         ["--mode", "adaptive", "--set", f"final_gather.rays={rays}"] + CACHE + budgets(s, True))
        for s, rays in ((1, 64), (2, 144), (4, 256))],
}


def run(scene: str, out: Path, args: list[str]) -> tuple[float, dict]:
    cmd = [str(ENGINE), "render", scene, "-o", str(out), "--quiet", "--seed", "1"] + args
    t = time.perf_counter()
    result = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if result.returncode != 0:
        sys.exit(f"error: {' '.join(cmd)} failed:\n{result.stderr.strip()}")
    return wall, json.loads(out.with_suffix(".stats.json").read_text())


def reference(scene: str, out: Path, spp: int) -> tuple[np.ndarray, float]:
    args = ["--mode", "reference", "--seed", "1000", "--set", f"sampling.spp={spp}"]
    version = subprocess.run([str(ENGINE), "--version"], capture_output=True,
                             text=True).stdout
    key = hashlib.sha256("\0".join([engine_identity(ENGINE, version), Path(scene).read_text(),
                                    json.dumps(args)]).encode()).hexdigest()[:12]
    exr = out / f"reference_{key}.exr"
    if not exr.is_file():
        print(f"error_vs_time: reference, {spp} spp (cached afterwards)", file=sys.stderr)
        cmd = [str(ENGINE), "render", scene, "-o", str(exr), "--quiet"] + args
        subprocess.run(cmd, check=True)
    ref = read_rgb(exr)
    noise = float(np.mean(read_layer(exr, "variance") / (ref ** 2 + 0.01)))
    return ref, noise


def chart(points: dict[str, list[dict]], scene: str, reference_spp: int, png: str) -> None:
    """Error against wall time, one line per configuration (needs matplotlib)."""
    import matplotlib
    import matplotlib.ticker
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, pts in points.items():
        t = [p["wall"] for p in pts]
        axes[0].plot(t, [max(p["relmse_net"], 1e-6) for p in pts], "o-", label=name)
        axes[1].plot(t, [p["flip"] for p in pts], "o-", label=name)
    for ax, title in zip(axes, ["relMSE (reference noise subtracted)", "mean HDR-FLIP"]):
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_yscale("log")
        ax.set_xlabel("wall time of the whole process, s (2 vCPU)")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{scene}: error against the engine's {reference_spp}-spp "
                 "path-traced reference")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    print(f"wrote {png}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default="scenes/cornell.yaml")
    parser.add_argument("--out", default="out/bench/error_vs_time", help="folder for renders")
    parser.add_argument("--reference-spp", type=int, default=1024)
    parser.add_argument("--png", help="write the chart here (needs matplotlib)")
    parser.add_argument("--json", help="write the measured points here")
    parser.add_argument("--only", action="append", help="only these configurations")
    parser.add_argument("--replot", metavar="JSON",
                        help="only draw --png from the points of an earlier --json")
    args = parser.parse_args(argv)
    if args.replot:
        chart(json.loads(Path(args.replot).read_text())["points"], args.scene,
              args.reference_spp, args.png)
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ref, noise = reference(args.scene, out, args.reference_spp)
    print(f"reference: {args.reference_spp} spp, its own relMSE noise {noise:.5f}")
    print("| configuration | budget | wall s | relMSE | relMSE - ref. noise | mean FLIP |"
          " eye+shadow+photon+gather rays |")
    print("|---|---|---|---|---|---|---|")
    points: dict[str, list[dict]] = {}
    for name, runs in CONFIGS.items():
        if args.only and name not in args.only:
            continue
        for i, (label, extra) in enumerate(runs):
            exr = out / f"{name.replace(' ', '_').replace('+', 'and')}_{i}.exr"
            if i == 0:  # warm-up: PoCL compiles on first launch (the budgets share it)
                run(args.scene, exr, extra)
            wall, stats = run(args.scene, exr, extra)
            img = read_rgb(exr)
            rel = relative_mse(img, ref)
            flip, _ = mean_flip(img, ref)
            rays = stats["rays"]
            total = sum(int(rays.get(k, 0)) for k in ("eye", "shadow", "photon", "bounce"))
            total += int(stats.get("indirect", {}).get("final_gather_rays", 0))
            points.setdefault(name, []).append(
                dict(label=label, wall=wall, relmse=rel, relmse_net=rel - noise, flip=flip,
                     rays=total))
            print(f"| {name} | {label} | {wall:.1f} | {rel:.5f} | {rel - noise:.5f} | "
                  f"{flip:.4f} | {total / 1e6:.1f} M |", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(dict(noise=noise, points=points), indent=1))
    if args.png:
        chart(points, args.scene, args.reference_spp, args.png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
