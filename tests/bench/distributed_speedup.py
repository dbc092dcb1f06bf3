"""The speed-up table of docs/SCALING.md: one progressive render of a scene (default
scenes/cornell.yaml at 150 x 225, 16 passes) three ways, on this machine:

- the single-process render with every core (`apm-engine render --passes N`),
- apm.distributed on a LocalCluster of 1 single-threaded worker process,
- apm.distributed on a LocalCluster of 2 single-threaded worker processes,

each timed from the call to the finished image (the cluster's start-up apart, printed on
its own), and checks that the three images are the same bits. Run it under the CPU lock:

    flock /tmp/apm-cpu.lock .venv/bin/python tests/bench/distributed_speedup.py
"""

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "cornell.yaml"))
    ap.add_argument("--passes", type=int, default=16)
    ap.add_argument("--width", type=int, default=150)
    ap.add_argument("--height", type=int, default=225)
    ap.add_argument("--engine", default=str(ROOT / "build" / "engine" / "apm-engine"))
    a = ap.parse_args()

    import apm.distributed as ad
    from apm import metrics
    from distributed import Client, LocalCluster

    overrides = {"image.width": a.width, "image.height": a.height}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "single.exr"
        sets = [x for k, v in overrides.items() for x in ("--set", f"{k}={v}")]
        t = time.perf_counter()
        subprocess.run([a.engine, "render", a.scene, "--passes", str(a.passes), "-o",
                        str(out), "--quiet", *sets], check=True)
        single_s = time.perf_counter() - t
        rows.append(("single process, all cores", single_s, None))
        ref = metrics.read_rgb(out)

        for workers in (1, 2):
            t = time.perf_counter()
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster, Client(cluster) as c:
                startup = time.perf_counter() - t
                t = time.perf_counter()
                r = ad.render(a.scene, c, passes=a.passes, overrides=overrides)
                rows.append((f"LocalCluster, {workers} x 1 thread",
                             time.perf_counter() - t, startup))
            same = np.array_equal(r.image, ref)
            print(f"{workers} worker(s): image equals the single-process one: {same}")

    print(f"\n{a.passes} passes, {a.width} x {a.height}, {Path(a.scene).name}\n")
    print("| run | seconds | cluster start-up s | speed-up over 1 worker |")
    print("|---|---|---|---|")
    one = rows[1][1]
    for name, s, startup in rows:
        st = "" if startup is None else f"{startup:.1f}"
        print(f"| {name} | {s:.1f} | {st} | {one / s:.2f} |")


if __name__ == "__main__":
    main()
