#!/usr/bin/env python3
"""Progressive convergence on scenes/cornell.yaml: relMSE and HDR-FLIP against the
reference path tracer as a progressive render runs (docs/PERFORMANCE.md, "Progressive
convergence").

1. The reference: ``--mode reference`` at --reference-spp, cached under --out by a hash
   of ``apm-engine --version``, the scene and its arguments (apm.table1's helpers), with
   its own noise (the relMSE its variance layer predicts) subtracted from every relMSE.
2. The single-pass adaptive default (the scene as it is): the error to beat by 10x.
3. Progressive runs, each ``--time --seconds --checkpoint-every 1``: adaptive (the
   scene's mode), conventional, and adaptive with ``progressive.decisions=reuse``.
   Every checkpoint (the whole output set, renamed in by the engine) is copied as it
   lands, checked against its stats' SHA-256 manifest, and timed by its stats: the sum
   of its passes' ``progressive.pass_seconds`` (checkpoint writes and start-up left out).
4. The log-log slope of relMSE against time (least squares over the checkpoints in
   --fit-from..--seconds), when relMSE first falls 10x below the single pass, relMSE at
   100 s against 0.001, and adaptive against conventional at equal time.

Writes a PNG chart (--chart) and a Markdown section (--doc: replaces the section
"Progressive convergence" of that file, e.g. docs/PERFORMANCE.md). Needs matplotlib
(python/requirements-bench.txt). With APM_CPU_LOCK set to a lock file, each engine run
holds it (flock), so that builds beside it do not share its cores.

    .venv/bin/python tests/bench/progressive_convergence.py --seconds 300 \\
        --doc docs/PERFORMANCE.md --chart docs/images/progressive_convergence.png
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import fcntl
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from apm import metrics, table1  # noqa: E402

SCENE = "scenes/cornell.yaml"
SECTION = "## Progressive convergence"
# A lock file shared with builds beside the benchmark (APM_CPU_LOCK): each engine run
# holds it, so that nothing else shares its cores.
LOCK = (["flock", os.environ["APM_CPU_LOCK"]]
        if os.environ.get("APM_CPU_LOCK") and shutil.which("flock") else [])
# (key, label, engine arguments)
MODES = [
    ("adaptive", "adaptive progressive", []),
    ("conventional", "conventional progressive", ["--mode", "conventional"]),
    ("reuse", "adaptive progressive, decisions: reuse",
     ["--set", "progressive.decisions=reuse"]),
]


@dataclass
class Checkpoint:
    passes: int
    seconds: float  # the sum of its passes' times
    exr: Path
    relmse: float = math.nan  # less the reference's own noise
    flip: float = math.nan


@contextlib.contextmanager
def cpu_lock():
    """Holds APM_CPU_LOCK (if set) around in-process work, as LOCK does for engine runs."""
    if not os.environ.get("APM_CPU_LOCK"):
        yield
        return
    with open(os.environ["APM_CPU_LOCK"], "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def engine_path(given: str | None) -> Path:
    path = Path(given) if given else ROOT / "build" / "engine" / "apm-engine"
    if not path.is_file():
        sys.exit(f"error: no engine at {path}: build it first (README, Quick start)")
    return path


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def engine_run(cmd: list[str]) -> None:
    result = subprocess.run(LOCK + cmd, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"error: {' '.join(cmd)} failed:\n{result.stderr.strip()}")


def size_args(sets: list[str]) -> list[str]:
    return [a for s in sets for a in ("--set", s)]


def reference(out: Path, spp: int, sets: list[str]) -> tuple[table1.Run, float]:
    """The path-traced reference, rendered in-process as Table 1's is and cached by its
    key (the engine's identity, the scene and every setting)."""
    settings = table1.reference_settings(spp)
    overrides = table1.parse_sets(sets)
    exr = out / f"cornell_reference_{table1.reference_key(SCENE, overrides, settings)}.exr"
    if not exr.is_file():
        print(f"progressive: reference, {spp} spp (cached afterwards)", file=sys.stderr)
        with cpu_lock():
            ref = table1.render(SCENE, exr, settings, overrides)
    else:
        ref = table1.Run("reference", exr, json.loads(exr.with_suffix(".stats.json").read_text()),
                         metrics.read_rgb(exr))
    return ref, table1.reference_noise(ref)


def progressive(engine: Path, out: Path, key: str, args: list[str],
                seconds: float, sets: list[str]) -> list[Checkpoint]:
    """Runs one progressive render, copying each checkpoint as it lands."""
    folder = out / f"progressive_{key}"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    exr, stats = folder / "x.exr", folder / "x.stats.json"
    cmd = LOCK + [str(engine), "render", SCENE, "-o", str(exr), "--layers", "beauty",
                  "--time", str(seconds), "--checkpoint-every", "1", "--quiet"] + \
        size_args(sets) + args
    print(f"progressive: {key}, {seconds:g} s", file=sys.stderr)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen: dict[int, Checkpoint] = {}
    last = None

    def take() -> None:
        nonlocal last
        try:
            stamp = stats.stat().st_mtime_ns, stats.stat().st_ino
        except FileNotFoundError:
            return
        if stamp == last:
            return
        try:
            s = json.loads(stats.read_text())
            copy = folder / f"pass_{s['progressive']['passes']:05d}.exr"
            shutil.copyfile(exr, copy)
        except (OSError, ValueError, KeyError):
            return  # caught mid-rename: the next poll sees it whole
        if sha256(copy) != s["outputs"]["x.exr"]["sha256"]:
            copy.unlink()  # the next set's EXR already: skip this one
            return
        last = stamp
        n = s["progressive"]["passes"]
        seen[n] = Checkpoint(n, float(sum(s["progressive"]["pass_seconds"])), copy)

    while proc.poll() is None:
        take()
        time.sleep(0.02)
    take()
    err = proc.stderr.read()
    if proc.returncode != 0:
        sys.exit(f"error: {' '.join(cmd)} failed:\n{err.strip()}")
    return [seen[n] for n in sorted(seen)]


def reload(out: Path, key: str) -> list[Checkpoint]:
    """A finished run's checkpoints again (--reuse-runs): the copies progressive() left,
    timed by the final stats' per-pass times."""
    folder = out / f"progressive_{key}"
    seconds = json.loads((folder / "x.stats.json").read_text())["progressive"]["pass_seconds"]
    return [Checkpoint(n, float(sum(seconds[:n])), exr)
            for exr in sorted(folder.glob("pass_*.exr"))
            if (n := int(exr.stem.split("_")[1])) <= len(seconds)]


def slope(points: list[Checkpoint], lo: float, hi: float) -> tuple[float, float, int]:
    """Least-squares slope of log relMSE against log time over [lo, hi], its standard
    error, and the number of points."""
    xs = [(math.log(c.seconds), math.log(c.relmse)) for c in points
          if lo <= c.seconds <= hi and c.relmse > 0]
    if len(xs) < 3:
        return math.nan, math.nan, len(xs)
    x, y = np.array(xs).T
    (b, a), cov = np.polyfit(x, y, 1, cov=True)
    return float(b), float(math.sqrt(cov[0, 0])), len(xs)


def at_time(points: list[Checkpoint], t: float) -> Checkpoint | None:
    """The last checkpoint at or before time t."""
    before = [c for c in points if c.seconds <= t]
    return before[-1] if before else None


def chart(path: Path, runs: dict[str, list[Checkpoint]], single: float, noise: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    for key, label, _ in MODES:
        pts = [c for c in runs.get(key, []) if c.relmse > 0]
        if pts:
            ax.loglog([c.seconds for c in pts], [c.relmse for c in pts], ".-", label=label,
                      markersize=3)
    ax.axhline(single, color="grey", ls="--", lw=1, label="single-pass adaptive default")
    ax.axhline(single / 10, color="grey", ls=":", lw=1, label="10x below it")
    ax.axhline(0.001, color="black", ls=":", lw=1, label="relMSE 0.001")
    ax.axvline(100, color="black", ls="-", lw=0.5)
    ax.set_xlabel("time of the passes (s)")
    ax.set_ylabel(f"relMSE − reference noise ({noise:.4f})")
    ax.set_title("scenes/cornell.yaml: progressive convergence")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


def report(args, ref: table1.Run, noise: float, single_rel: float, single_flip: float,
           single_s: float, runs: dict[str, list[Checkpoint]], chart_path: Path,
           doc_dir: Path) -> list[str]:
    cmdline = " ".join([".venv/bin/python tests/bench/progressive_convergence.py"] +
                       (args.argv or []))
    ad, conv = runs["adaptive"], runs["conventional"]
    lines = [SECTION, "",
             f"Generated by `{cmdline}` on {datetime.date.today().isoformat()}: "
             f"`{SCENE}` at {args.size_text}, every figure from the stats and "
             "checkpoints of that run, on the shared 2-core machine"
             + (", each engine run holding the CPU lock (`APM_CPU_LOCK`)" if LOCK else "")
             + ". Time is the sum of the passes' own times "
             "(`progressive.pass_seconds`: checkpoint writes and start-up left out). "
             f"The reference is `--mode reference` at {args.reference_spp} spp "
             f"({ref.stats['time_s']['total']:.0f} s; cached); its own noise, "
             f"mean(variance / (r² + 0.01)) from its variance layer, is {noise:.5f}, "
             "and is subtracted from every relMSE below (the expected share of the "
             "reference's noise in a relMSE against it). FLIP is mean HDR-FLIP against "
             "the same reference (its noise is not subtracted there).", "",
             f"![relMSE against time]({Path(os.path.relpath(chart_path, doc_dir)).as_posix()})", ""]
    lines += ["| run | passes in the budget | s per pass | log-log slope of relMSE "
              f"over {args.fit_from:g}–{args.seconds:g} s (± s.e., points) | relMSE at the "
              "end | FLIP at the end |", "|---|---|---|---|---|---|"]
    for key, label, _ in MODES:
        pts = runs.get(key)
        if not pts:
            continue
        b, se, n = slope(pts, args.fit_from, args.seconds)
        end = pts[-1]
        lines.append(f"| {label} | {end.passes} | {end.seconds / end.passes:.2f} | "
                     f"{b:.3f} ± {se:.3f} ({n}) | {end.relmse:.5f} | {end.flip:.4f} |")
    lines.append(f"| single-pass adaptive default (no progressive) | 1 | {single_s:.2f} | | "
                 f"{single_rel:.5f} | {single_flip:.4f} |")
    lines.append("")

    b, se, _ = slope(ad, args.fit_from, args.seconds)
    tenth = next((c for c in ad if c.relmse <= single_rel / 10), None)
    at100 = at_time(ad, 100)
    lines += ["Targets (adaptive progressive, the scene's own mode):", ""]
    lines.append(f"- log-log slope over {args.fit_from:g}–{args.seconds:g} s: **{b:.3f}** "
                 f"(target ≤ −0.55: {'met' if b <= -0.55 else 'missed'}"
                 + ("" if b <= -0.55 else f" by {b + 0.55:.3f}") + ").")
    if tenth:
        lines.append(f"- relMSE 10× below the single-pass default ({single_rel / 10:.5f}) "
                     f"first at **{tenth.seconds:.1f} s** (pass {tenth.passes}; target "
                     f"≤ 100 s: {'met' if tenth.seconds <= 100 else 'missed'}).")
    else:
        best = min(ad, key=lambda c: c.relmse)
        lines.append(f"- relMSE never fell 10× below the single-pass default "
                     f"({single_rel / 10:.5f}) within {args.seconds:g} s (target ≤ 100 s: "
                     f"missed): the lowest was {best.relmse:.5f} at {best.seconds:.0f} s, "
                     f"{single_rel / best.relmse:.1f}× below it.")
    if at100 and ad[-1].seconds >= 100:
        lines.append(f"- at 100 s (pass {at100.passes}, {at100.seconds:.1f} s): relMSE "
                     f"**{at100.relmse:.5f}**, {at100.relmse / 0.001:.1f}× the 0.001 mark.")
    elif at100:
        lines.append(f"- 100 s not reached: at the end ({ad[-1].seconds:.1f} s, pass "
                     f"{ad[-1].passes}) relMSE **{ad[-1].relmse:.5f}**, "
                     f"{ad[-1].relmse / 0.001:.1f}× the 0.001 mark.")
    lines.append("")

    lines += ["Adaptive against conventional progressive at equal time (each conventional "
              "checkpoint against the last adaptive one at or before its time):", "",
              "| time (s) | conventional passes | relMSE | FLIP | adaptive passes | relMSE | "
              "FLIP | relMSE adaptive / conventional |", "|---|---|---|---|---|---|---|---|"]
    for c in conv:
        a = at_time(ad, c.seconds)
        if a is None:
            lines.append(f"| {c.seconds:.1f} | {c.passes} | {c.relmse:.5f} | {c.flip:.4f} "
                         "| – | | | |")
            continue
        lines.append(f"| {c.seconds:.1f} | {c.passes} | {c.relmse:.5f} | {c.flip:.4f} | "
                     f"{a.passes} | {a.relmse:.5f} | {a.flip:.4f} | "
                     f"{a.relmse / c.relmse:.2f} |")
    lines.append("")
    reuse = runs.get("reuse")
    if reuse:
        lines += ["`progressive.decisions`, adaptive, at equal time (each `reuse` "
                  "checkpoint of a few against the last `repredict` one at or before it):",
                  "", "| time (s) | repredict passes | relMSE | reuse passes | relMSE |",
                  "|---|---|---|---|---|"]
        marks = sorted({min(reuse, key=lambda c: abs(c.seconds - t)).passes
                        for t in (5, 10, 20, 50, 100, 200, 300) if t <= args.reuse_seconds}
                       | {reuse[-1].passes})
        for c in (r for r in reuse if r.passes in marks):
            a = at_time(ad, c.seconds)
            if a:
                lines.append(f"| {c.seconds:.1f} | {a.passes} | {a.relmse:.5f} | "
                             f"{c.passes} | {c.relmse:.5f} |")
        lines.append("")
    return lines


def replace_section(doc: Path, lines: list[str]) -> None:
    text = doc.read_text()
    new = "\n".join(lines).rstrip() + "\n"
    start = text.find(SECTION + "\n")
    if start < 0:
        text = text.rstrip() + "\n\n" + new
    else:
        end = text.find("\n## ", start + len(SECTION))
        text = text[:start] + new + ("\n" + text[end + 1:] if end >= 0 else "")
    doc.write_text(text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--engine", help="apm-engine binary (default build/engine/apm-engine)")
    parser.add_argument("--out", default="out/bench", help="folder for the renders")
    parser.add_argument("--seconds", type=float, default=300,
                        help="time budget of each progressive run (default 300)")
    parser.add_argument("--reuse-seconds", type=float, default=100,
                        help="time budget of the decisions: reuse run (0: none; default 100)")
    parser.add_argument("--fit-from", type=float, default=2, help="slope fit from (s)")
    parser.add_argument("--reference-spp", type=int, default=2048)
    parser.add_argument("--width", type=int, default=0,
                        help="image width (0: the scene's, 300); the height follows "
                        "the scene's 2:3 unless --height is given")
    parser.add_argument("--height", type=int, default=0, help="image height")
    parser.add_argument("--flip-points", type=int, default=24,
                        help="adaptive checkpoints (log-spaced) that get a FLIP too")
    parser.add_argument("--doc", help="Markdown file whose section is replaced")
    parser.add_argument("--chart", default="out/bench/progressive_convergence.png")
    parser.add_argument("--reuse-runs", action="store_true",
                        help="measure the progressive runs already under --out again "
                        "instead of rendering them")
    args = parser.parse_args(argv)
    args.argv = argv if argv is not None else sys.argv[1:]
    engine = engine_path(args.engine)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    sets: list[str] = []
    if args.width > 0:
        height = args.height if args.height > 0 else args.width * 3 // 2
        sets = [f"image.width={args.width}", f"image.height={height}"]
        args.size_text = f"{args.width} × {height} (the scene is 300 × 450)"
    else:
        args.size_text = "its own size (300 × 450)"
    ref, noise = reference(out, args.reference_spp, sets)
    print("progressive: single-pass adaptive default", file=sys.stderr)
    single_exr = out / "progressive_single.exr"
    if not (args.reuse_runs and single_exr.is_file()):
        engine_run([str(engine), "render", SCENE, "-o", str(single_exr), "--quiet"] +
                   size_args(sets))
    single_img = metrics.read_rgb(single_exr)
    single_rel = metrics.relative_mse(single_img, ref.image) - noise
    single_flip = metrics.mean_flip(single_img, ref.image)[0]
    single_s = json.loads(single_exr.with_suffix(".stats.json").read_text())["time_s"]["total"]

    runs: dict[str, list[Checkpoint]] = {}
    for key, _, extra in MODES:
        seconds = args.reuse_seconds if key == "reuse" else args.seconds
        if seconds > 0:
            runs[key] = (reload(out, key) if args.reuse_runs else
                         progressive(engine, out, key, extra, seconds, sets))
    print("progressive: metrics", file=sys.stderr)
    for key, pts in runs.items():
        for c in pts:
            c.relmse = metrics.relative_mse(metrics.read_rgb(c.exr), ref.image) - noise
    # FLIP (slower) where the report uses it: every conventional checkpoint, the adaptive
    # ones matched with them, a log-spaced few more, and each run's last.
    ad = runs["adaptive"]
    want = {id(p[-1]) for p in runs.values() if p} | {id(c) for c in runs["conventional"]}
    want |= {id(a) for c in runs["conventional"] if (a := at_time(ad, c.seconds))}
    for t in np.geomspace(max(ad[0].seconds, 0.1), ad[-1].seconds, args.flip_points):
        if (a := at_time(ad, t)):
            want.add(id(a))
    for pts in runs.values():
        for c in pts:
            if id(c) in want:
                c.flip = metrics.mean_flip(metrics.read_rgb(c.exr), ref.image)[0]
    (out / "progressive_convergence.json").write_text(json.dumps({
        "reference_noise": noise, "single": [single_rel, single_flip, single_s],
        "runs": {k: [[c.passes, c.seconds, c.relmse, c.flip] for c in p]
                 for k, p in runs.items()}}, indent=1))

    chart_path = Path(args.chart)
    chart(chart_path, runs, single_rel, noise)
    doc = Path(args.doc) if args.doc else out / "PROGRESSIVE.md"
    lines = report(args, ref, noise, single_rel, single_flip, single_s, runs,
                   chart_path.resolve(), doc.resolve().parent)
    if args.doc:
        replace_section(doc, lines)
    else:
        doc.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"progressive: wrote {doc} and {chart_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
