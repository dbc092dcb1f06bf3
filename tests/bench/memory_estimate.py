#!/usr/bin/env python3
"""The resource plan's memory estimate against the measured peak RSS.

Renders every shipped scene (scenes/*.yaml) at its own size in both modes (and
Cornell with a large photon budget and a large image, LARGE) under
/usr/bin/time -v, reads "Maximum resident set size" and the stats' resources block
(docs/OUTPUTS.md), and prints one table row per render with estimate / measured.
Exits 1 when a ratio is outside [1/2, 2] (the target of docs/PERFORMANCE.md,
"Resource plan").

    python3 tests/bench/memory_estimate.py [--engine build/engine/apm-engine]
"""
import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# Beyond the shipped sizes, where the photon and image terms outgrow the runtime's.
CHEAP = ["--set", "sampling.aa=1", "--set", "sampling.light_samples=1"]
LARGE = [
    ("cornell", "conventional", "4M photons", CHEAP + ["--set", "photons.global=4000000"]),
    ("cornell", "adaptive", "global 1M cells", CHEAP + ["--set", "adaptive.global=1000000"]),
    ("cornell", "adaptive", "1200 x 1800",
     CHEAP + ["--set", "image.width=1200", "--set", "image.height=1800"]),
]


def measure(engine: Path, scene: Path, mode: str, out: Path,
            extra: list[str] = []) -> tuple[float, dict]:
    image = out / f"{scene.stem}.{mode}.exr"
    cmd = ["/usr/bin/time", "-v", str(engine), "render", str(scene), "--mode", mode,
           "-o", str(image), "--quiet", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stderr}")
    kb = re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr)
    stats = json.loads((out / f"{scene.stem}.{mode}.stats.json").read_text())
    return int(kb.group(1)) * 1024, stats


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", type=Path, default=ROOT / "build/engine/apm-engine")
    args = ap.parse_args()
    rows, bad = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        runs = [(s, m, "", []) for s in sorted((ROOT / "scenes").glob("*.yaml"))
                for m in ("adaptive", "conventional")]
        runs += [(ROOT / "scenes" / f"{s}.yaml", m, what, extra)
                 for s, m, what, extra in LARGE]
        for scene, mode, what, extra in runs:
            rss, st = measure(args.engine, scene, mode, Path(tmp), extra)
            res = st["resources"]
            est = res["estimate_bytes"]
            ratio = est / rss
            bad += not 0.5 <= ratio <= 2
            name = scene.stem + (f" ({what})" if what else "")
            rows.append((name, mode, rss / 1e6, est / 1e6,
                         res["bound_bytes"] / 1e6, ratio, res["peak_phase"],
                         st["time_s"]["total"]))
    print("| scene | mode | peak RSS (MB) | estimate (MB) | bound (MB) | estimate / RSS "
          "| estimated peak | time (s) |")
    print("|---|---|---:|---:|---:|---:|---|---:|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]:.0f} | {r[3]:.0f} | {r[4]:.0f} | {r[5]:.2f} "
              f"| {r[6]} | {r[7]:.1f} |")
    ratios = [r[5] for r in rows]
    print(f"\nratio range {min(ratios):.2f} .. {max(ratios):.2f}; "
          f"{bad} of {len(rows)} outside [0.5, 2]")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
