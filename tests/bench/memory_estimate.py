#!/usr/bin/env python3
"""The resource plan's memory estimate against the measured peak RSS.

Renders every shipped scene (scenes/*.yaml) at its own size in both modes under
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


def measure(engine: Path, scene: Path, mode: str, out: Path) -> tuple[float, dict]:
    image = out / f"{scene.stem}.{mode}.exr"
    cmd = ["/usr/bin/time", "-v", str(engine), "render", str(scene), "--mode", mode,
           "-o", str(image), "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stderr}")
    kb = re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr)
    stats = json.loads(image.with_suffix("").with_suffix(".stats.json").read_text())
    return int(kb.group(1)) * 1024, stats


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", type=Path, default=ROOT / "build/engine/apm-engine")
    args = ap.parse_args()
    rows, bad = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for scene in sorted((ROOT / "scenes").glob("*.yaml")):
            for mode in ("adaptive", "conventional"):
                rss, st = measure(args.engine, scene, mode, Path(tmp))
                res = st["resources"]
                est = res["estimate_bytes"]
                ratio = est / rss
                bad += not 0.5 <= ratio <= 2
                rows.append((scene.stem, mode, rss / 1e6, est / 1e6,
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
