#!/usr/bin/env python3
"""Signal trials for apm-engine's output sets (docs/RELIABILITY.md, "Signals").

Renders a small scene into a folder that already holds a good set (x.exr, x.png,
x.stats.json), then, trial by trial:

Half the signals come at a uniformly random time, half near the render's end, where
the files are written and renamed.

- SIGINT or SIGTERM at a random time (a quarter of them followed by a second signal
  within 50 ms): the exit code is 0 (the render had finished) or 128 + the signal
  (or death by the signal, when it came before the process had started up), an
  interrupted render prints only "error: interrupted" and leaves the previous set
  byte for byte, and no temporary is ever left;
- SIGKILL at a random time: no final file is truncated (every image reads back whole
  with iinfo, the stats parse), every mixed set (files from two renders) is one the
  stats' SHA-256 manifest detects, and the next render removes the temporaries left.

Exits 1 on any violation. Uses only the standard library and OpenImageIO's iinfo.
"""

import argparse
import hashlib
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FILES = ("x.exr", "x.png", "x.stats.json")
TEMP_MARK = ".apm-tmp."
SMALL = [
    "--set", "image.width=48", "--set", "image.height=72",
    "--set", "adaptive.global=20000", "--set", "adaptive.caustic=2000",
    "--set", "sampling.light_samples=9", "--quiet",
]


def sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def temporaries(folder):
    return sorted(p.name for p in folder.iterdir() if TEMP_MARK in p.name)


def command(engine, scene, folder, seed):
    return [engine, "render", scene, *SMALL, "--seed", str(seed),
            "-o", str(folder / "x.exr"), "-o", str(folder / "x.png")]


def render(engine, scene, folder, seed):
    r = subprocess.run(command(engine, scene, folder, seed), capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"signal_trials: a plain render failed ({r.returncode}): {r.stderr}")


def mismatched(folder):
    """The files whose bytes differ from the stats' manifest (the engine's own check)."""
    stats = json.loads((folder / "x.stats.json").read_text())
    outputs = stats.get("outputs", {})
    return [n for n, e in outputs.items()
            if (folder / n).exists() and sha256(folder / n) != e["sha256"]]


def readable(folder):
    """The final files that do not read back whole."""
    bad = []
    for name in ("x.exr", "x.png"):
        r = subprocess.run(["iinfo", "--hash", str(folder / name)], capture_output=True,
                           text=True)
        if r.returncode != 0 or "SHA-1" not in r.stdout:
            bad.append(name)
    try:
        json.loads((folder / "x.stats.json").read_text())
    except (OSError, ValueError):
        bad.append("x.stats.json")
    return bad


def signal_time(rng, duration):
    """Uniform over the render for half the trials, around its end (the output
    writing and the renames) for the other half."""
    if rng.random() < 0.5:
        return rng.uniform(0, 1.2 * duration)
    return rng.uniform(0.85 * duration, 1.05 * duration)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=50, help="trials of each kind")
    ap.add_argument("--engine", default="build/engine/apm-engine")
    ap.add_argument("--scene", default="scenes/cornell.yaml")
    ap.add_argument("--seed", type=int, default=1, help="for the random times")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    failures = []
    tally = {"finished": 0, "interrupted": 0, "before_start": 0, "double": 0, "killed": 0,
             "killed_temporaries": 0, "mixed": 0, "mixed_detected": 0}

    with tempfile.TemporaryDirectory(prefix="apm_signal_trials_") as tmp:
        folder = Path(tmp)
        t = time.monotonic()
        render(args.engine, args.scene, folder, 1)
        duration = time.monotonic() - t
        seed = 2

        for trial in range(args.trials):
            before = snapshot(folder)
            sig = rng.choice([signal.SIGINT, signal.SIGTERM])
            double = rng.random() < 0.25
            p = subprocess.Popen(command(args.engine, args.scene, folder, seed),
                                 stderr=subprocess.PIPE, text=True)
            seed += 1
            time.sleep(signal_time(rng, duration))
            p.send_signal(sig)
            if double:
                time.sleep(rng.uniform(0, 0.05))
                p.send_signal(sig)
                tally["double"] += 1
            err = p.communicate()[1]
            code = p.returncode
            where = f"{sig.name} trial {trial}{' (twice)' if double else ''}"
            if temporaries(folder):
                failures.append(f"{where}: temporaries left {temporaries(folder)}")
            if code == 0:
                tally["finished"] += 1
            elif code in (128 + sig, -sig):
                # -sig: the signal came before the process took it (start-up).
                tally["interrupted" if code > 0 else "before_start"] += 1
                if snapshot(folder) != before:
                    failures.append(f"{where}: the previous set changed")
                if code > 0 and not double and err != "error: interrupted\n":
                    failures.append(f"{where}: stderr {err!r}")
            else:
                failures.append(f"{where}: exit code {code}: {err}")
            if set(FILES) - set(os.listdir(folder)) or mismatched(folder):
                failures.append(f"{where}: not one whole set afterwards")

        for trial in range(args.trials):
            before = snapshot(folder)
            p = subprocess.Popen(command(args.engine, args.scene, folder, seed),
                                 stderr=subprocess.DEVNULL)
            seed += 1
            time.sleep(signal_time(rng, duration))
            p.kill()
            p.wait()
            tally["killed"] += p.returncode == -signal.SIGKILL
            where = f"SIGKILL trial {trial}"
            bad = readable(folder)
            if bad:
                failures.append(f"{where}: unreadable final files {bad}")
            # A file is the previous render's if its bytes are; mixed: both kinds.
            origin = {n: (folder / n).read_bytes() == before.get(n) for n in FILES}
            mixed = len(set(origin.values())) > 1
            detected = bool(mismatched(folder))
            tally["mixed"] += mixed
            tally["mixed_detected"] += mixed and detected
            if mixed != detected:
                failures.append(f"{where}: mixed {mixed} but detected {detected}")
            tally["killed_temporaries"] += len(temporaries(folder))
            # The next render cleans up after the killed one.
            render(args.engine, args.scene, folder, seed)
            seed += 1
            if temporaries(folder):
                failures.append(f"{where}: the next render left {temporaries(folder)}")

    print(f"signal_trials: a render takes {duration:.2f} s; {args.trials} SIGINT/SIGTERM "
          f"trials ({tally['double']} with a second signal): {tally['interrupted']} "
          f"interrupted, {tally['before_start']} killed during start-up, "
          f"{tally['finished']} finished first; {args.trials} SIGKILL trials "
          f"({tally['killed']} killed mid-render): {tally['killed_temporaries']} "
          f"temporaries left and removed by the next render, {tally['mixed']} mixed sets "
          f"({tally['mixed_detected']} detected); {len(failures)} failures")
    for f in failures:
        print("  " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
