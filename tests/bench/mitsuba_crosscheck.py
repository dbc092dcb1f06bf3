#!/usr/bin/env python3
"""Cross-checks apm-engine's reference path tracer against Mitsuba 3 on scenes/cornell.yaml.

The Mitsuba scene is tests/bench/cornell.xml, written by hand from the YAML. Both
renderers path-trace the same room; the check is
  - every wall's mean radiance (and the diffuse sphere's) within 1 %, over the pixels whose
    centre ray hits that surface, found with Mitsuba's own intersector and shrunk by one
    pixel so that no pixel straddles an edge;
  - relMSE against a high-spp Mitsuba image: apm-engine at S spp scores what Mitsuba
    itself scores at S spp (with another seed), within noise.
Not part of CI: it needs `scripts/setup.sh --bench` (Mitsuba 3.9.1 and Debian's LLVM 19)
and a few minutes. Mitsuba's images are cached under the output folder, keyed by a hash
of the XML, the sample count, the seed and Mitsuba's version; apm-engine's by its binary,
the scene and its settings. With --apm-scene tests/bench/cornell.xml apm-engine renders
the XML itself (its Mitsuba importer), so both renderers read the one file.

    .venv/bin/python tests/bench/mitsuba_crosscheck.py --spp 256 --ref-spp 4096
    .venv/bin/python tests/bench/mitsuba_crosscheck.py --apm-scene tests/bench/cornell.xml
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from apm.identity import engine_identity  # noqa: E402
from apm.metrics import mean_flip, read_layer, read_rgb, relative_mse  # noqa: E402

XML = ROOT / "tests" / "bench" / "cornell.xml"
SCENE = ROOT / "scenes" / "cornell.yaml"
LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"
# The surfaces whose means are compared; the mirror and glass spheres show other surfaces.
REGIONS = ["floor", "ceiling", "back_wall", "left_wall", "right_wall", "diffuse_sphere"]


def mitsuba():
    os.environ.setdefault("DRJIT_LIBLLVM_PATH", LLVM)
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    return mi


def digest(*parts: bytes | str) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(p if isinstance(p, bytes) else p.encode())
        h.update(b"\0")
    return h.hexdigest()[:16]


def mitsuba_render(out: Path, spp: int, seed: int) -> tuple[np.ndarray, float]:
    """Mitsuba's image (HxWx3 float64) and its render time, cached by content."""
    mi = mitsuba()
    key = digest(XML.read_bytes(), str(spp), str(seed), mi.__version__)
    cached = out / f"mitsuba_{spp}spp_seed{seed}_{key}.npz"
    if cached.exists():
        data = np.load(cached)
        return data["image"], float(data["seconds"])
    scene = mi.load_file(str(XML), spp=spp)
    t = time.perf_counter()
    image = np.array(mi.render(scene, seed=seed), dtype=np.float64)
    seconds = time.perf_counter() - t
    np.savez_compressed(cached, image=image, seconds=seconds)
    return image, seconds


def region_labels(width: int, height: int) -> dict[str, np.ndarray]:
    """Per region, the pixels whose centre ray (Mitsuba's camera and intersector) hits it
    and whose four neighbours hit it too."""
    mi = mitsuba()
    scene = mi.load_file(str(XML), spp=1, optimize=False)  # keeps each shape apart
    ys, xs = np.mgrid[0:height, 0:width]
    uv = mi.Point2f(((xs + 0.5) / width).ravel().astype(np.float32),
                    ((ys + 0.5) / height).ravel().astype(np.float32))
    ray, _ = scene.sensors()[0].sample_ray(0.0, 0.0, uv, mi.Point2f(0.5, 0.5))
    hit = scene.ray_intersect(ray)
    masks = {}
    for shape in scene.shapes():
        if shape.id() not in REGIONS:
            continue
        m = np.array(hit.shape == mi.ShapePtr(shape)).reshape(height, width)
        inner = m.copy()
        inner[1:, :] &= m[:-1, :]
        inner[:-1, :] &= m[1:, :]
        inner[:, 1:] &= m[:, :-1]
        inner[:, :-1] &= m[:, 1:]
        inner[[0, -1], :] = False
        inner[:, [0, -1]] = False
        masks[shape.id()] = inner
    return masks


def engine_render(engine: Path, scene: Path, out: Path, spp: int,
                  seed: int) -> tuple[np.ndarray, np.ndarray, dict]:
    """apm-engine's reference image of `scene` (the YAML, or the XML Mitsuba renders), its
    variance layer and stats, cached by the engine's identity, the scene file and the
    settings."""
    version = subprocess.run([str(engine), "--version"], capture_output=True, text=True,
                             check=True).stdout
    args = ["--mode", "reference", "--set", f"sampling.spp={spp}", "--seed", str(seed)]
    key = digest(engine_identity(engine, version), scene.read_bytes(), " ".join(args))
    exr = out / f"apm_reference_{scene.suffix[1:]}_{spp}spp_seed{seed}_{key}.exr"
    if not exr.exists():
        subprocess.run([str(engine), "render", str(scene), *args, "-o", str(exr), "--quiet"],
                       check=True)
    stats = json.loads(exr.with_suffix(".stats.json").read_text())
    return read_rgb(exr), read_layer(exr, "variance"), stats


def luminance(rgb: np.ndarray) -> np.ndarray:
    return rgb @ np.array([0.2126, 0.7152, 0.0722])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spp", type=int, default=256, help="samples per pixel of both tests")
    ap.add_argument("--ref-spp", type=int, default=4096, help="of the Mitsuba reference")
    ap.add_argument("--engine", default=str(ROOT / "build" / "engine" / "apm-engine"))
    ap.add_argument("--out", default=str(ROOT / "out" / "bench" / "mitsuba"))
    ap.add_argument("--json", help="also write the figures here")
    ap.add_argument("--apm-scene", default=str(SCENE),
                    help="the scene apm-engine renders: scenes/cornell.yaml (default) or "
                         "tests/bench/cornell.xml, the very file Mitsuba renders")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    ref, ref_s = mitsuba_render(out, a.ref_spp, seed=1)
    mts, mts_s = mitsuba_render(out, a.spp, seed=2)
    apm, apm_var, stats = engine_render(Path(a.engine), Path(a.apm_scene), out, a.spp, seed=3)
    height, width = ref.shape[:2]
    masks = region_labels(width, height)

    rows, worst = [], 0.0
    for name in REGIONS:
        m = masks[name]
        r, e, t = (float(luminance(img[m]).mean()) for img in (ref, apm, mts))
        # The standard error of the engine's region mean, from its own variance layer.
        se = float(np.sqrt(luminance(apm_var[m]).sum()) / m.sum())
        diff = e / r - 1
        worst = max(worst, abs(diff))
        rows.append({"region": name, "pixels": int(m.sum()), "mitsuba": r, "apm": e,
                     "apm_vs_mitsuba": diff, "apm_std_error": se / r,
                     "mitsuba_same_spp_vs_ref": t / r - 1})
    figures = {
        "spp": a.spp, "ref_spp": a.ref_spp, "regions": rows, "worst_region": worst,
        "relmse_apm": relative_mse(apm, ref), "relmse_mitsuba_same_spp": relative_mse(mts, ref),
        "flip_apm": mean_flip(apm, ref)[0], "flip_mitsuba_same_spp": mean_flip(mts, ref)[0],
        "seconds": {"mitsuba_ref": ref_s, "mitsuba_same_spp": mts_s,
                    "apm": stats["time_s"]["total"]},
    }

    print(f"Cornell, {width} x {height}: apm-engine --mode reference at {a.spp} spp and "
          f"Mitsuba 3 at {a.spp} spp, both against Mitsuba 3 at {a.ref_spp} spp\n")
    print("| region | pixels | Mitsuba mean | apm mean | apm / Mitsuba - 1 | apm std. error |"
          " Mitsuba (same spp) - 1 |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['region']} | {r['pixels']} | {r['mitsuba']:.4f} | {r['apm']:.4f} | "
              f"{100 * r['apm_vs_mitsuba']:+.2f} % | {100 * r['apm_std_error']:.2f} % | "
              f"{100 * r['mitsuba_same_spp_vs_ref']:+.2f} % |")
    print(f"\n| image at {a.spp} spp | relMSE | mean FLIP | render s |\n|---|---|---|---|")
    print(f"| apm-engine reference | {figures['relmse_apm']:.5f} | {figures['flip_apm']:.4f} | "
          f"{figures['seconds']['apm']:.1f} |")
    print(f"| Mitsuba 3 (seed 2) | {figures['relmse_mitsuba_same_spp']:.5f} | "
          f"{figures['flip_mitsuba_same_spp']:.4f} | {mts_s:.1f} |")
    if a.json:
        Path(a.json).write_text(json.dumps(figures, indent=2) + "\n")
    ok = worst <= 0.01
    print(f"\nworst region {100 * worst:.2f} % ({'within' if ok else 'beyond'} 1 %)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
