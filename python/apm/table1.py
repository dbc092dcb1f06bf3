"""Reproduce the paper's Table 1: ``.venv/bin/python -m apm.table1``.

Renders each scene in the five configurations of the paper's table (conventional;
AD in photon tracing only; AD for the area light only; both; AD everywhere), all with the
paper's ``indirect: direct`` estimate, plus the rows beyond the paper (EXTRA_CONFIGS), a
second conventional render with another seed (the noise floor), and an unbiased
reference: the engine's path tracer (``--mode reference``, docs/METHOD.md), cached on disk
by a hash of the engine's version, the scene and its settings. Then it writes a Markdown
report: the paper's rows next to the measured ones, stage times, image metrics against
the reference (with the reference's own noise floor, from its variance layer) and
thumbnails.

Run from the repository root after ``bash scripts/setup.sh``. The report goes to
``out/table1/TABLE1.md`` (``--out``, ``--doc``); ``--doc docs/TABLE1.md`` regenerates the
committed one.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import apm
from apm import _engine, metrics
from apm.identity import engine_identity

ROOT = Path(__file__).resolve().parents[2]

# A render's settings: apm.render's keywords (mode, seed, ...) and "sets", its overrides
# by dotted path (the command line's --mode, --seed and --set).
# (key, label, paper's figure, settings)
CONFIGS = [
    ("conventional", "conventional", "Fig. 5", dict(mode="conventional")),
    ("ad_photons", "AD in photon tracing only", "Fig. 6",
     dict(mode="adaptive", sets={"adaptive.light": False, "adaptive.aa": False})),
    ("ad_light", "AD for the area light only", "Fig. 7",
     dict(mode="adaptive", sets={"adaptive.photons": False, "adaptive.aa": False})),
    ("ad_photons_light", "AD in photon tracing + area light", "",
     dict(mode="adaptive", sets={"adaptive.aa": False})),
    ("ad_all", "AD everywhere", "Fig. 8", dict(mode="adaptive")),
]
# The paper's columns keep its estimate of indirect light whatever the scene's default.
CONFIGS = [(k, label, fig, dict(s, sets={**s.get("sets", {}), "indirect": "direct"}))
           for k, label, fig, s in CONFIGS]
# Beyond the paper: its adaptive method with the dual-number irradiance cache for
# indirect light (docs/METHOD.md §9).
EXTRA_CONFIGS = [
    ("ad_all_cache", "AD everywhere + cache", "",
     dict(mode="adaptive", sets={"indirect": "final_gather", "final_gather.cache": True})),
]
ALL_CONFIGS = CONFIGS + EXTRA_CONFIGS

# The paper's Table 1 (Namae & Makino, 2002; Cornell box, 300 x 450, Pentium 4 2.0 GHz).
PAPER = {
    "conventional": dict(caustic_emitted=25000, global_emitted=500000, caustic_stored=15538,
                         global_stored=713106, light=300 * 450, aa=300 * 450, time=15538),
    "ad_photons": dict(caustic_emitted=5000, global_emitted=100000, caustic_stored=4383,
                       global_stored=149957, time=11056),
    "ad_light": dict(light=10384, time=2159),
    "ad_photons_light": dict(time=1272),
    "ad_all": dict(caustic_emitted=5000, global_emitted=100000, caustic_stored=4383,
                   global_stored=149957, light=10384, aa=3386, time=121),
}


@dataclass
class Run:
    key: str
    exr: Path
    stats: dict
    image: np.ndarray = field(repr=False, default=None)


def parse_sets(sets: list[str]) -> dict[str, str]:
    """--set KEY.PATH=VALUE options as overrides."""
    out = {}
    for s in sets:
        key, eq, value = s.partition("=")
        if not eq:
            sys.exit(f"error: --set {s}: expected KEY.PATH=VALUE, e.g. image.width=150")
        out[key.strip()] = value
    return out


def render(scene: str, out: Path, settings: dict, sets: dict[str, str]) -> Run:
    """One render in-process (apm.render, the command line's path), written as
    ``apm-engine render SCENE -o OUT.exr -o OUT.png`` writes it: the PNG beside the EXR is
    the thumbnails' source (tone-mapped by the engine)."""
    settings = dict(settings)
    try:
        loaded = apm.load(scene, {**sets, **settings.pop("sets", {})})
        result = apm.render(loaded, **settings)
        result.write(out, out.with_suffix(".png"))
    except (apm.SceneError, OSError, RuntimeError) as err:
        sys.exit(f"error: {scene} ({settings}): {err}")
    return Run(out.stem, out, result.stats, metrics.read_rgb(out))


def reference_settings(spp: int) -> dict:
    """The unbiased path tracer at `spp` samples per pixel, its own seed."""
    return dict(mode="reference", seed=1000, sets={"sampling.spp": spp})


def describe(settings: dict) -> str:
    """Settings as the command line's options, for the report."""
    words = [f"--mode {settings['mode']}"] if "mode" in settings else []
    if "seed" in settings:
        words.append(f"--seed {settings['seed']}")
    words += [f"--set {k}={json.dumps(v) if not isinstance(v, str) else v}"
              for k, v in settings.get("sets", {}).items()]
    return " ".join(words)


def reference_key(scene: str, sets: dict[str, str], ref: dict) -> str:
    """The reference's cache key: the engine's identity, the scene and every setting."""
    identity = engine_identity(Path(_engine.__file__), _engine.version())
    text = "\0".join([identity, Path(scene).read_text(),
                      json.dumps([sets, ref], sort_keys=True)])
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def reference_noise(ref: Run) -> float:
    """The relMSE the reference's own noise contributes: mean(var / (r^2 + 0.01)) over its
    variance layer (the variance of each pixel's mean)."""
    var = metrics.read_layer(ref.exr, "variance")
    return float(np.mean(var / (ref.image ** 2 + 0.01)))


def thumbnail(src: Path, dst: Path, width: int) -> None:
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(src))
    spec = buf.spec()
    height = max(1, round(spec.height * width / spec.width))
    small = oiio.ImageBufAlgo.resize(buf, roi=oiio.ROI(0, width, 0, height, 0, 1, 0, 3))
    if not small.write(str(dst)):
        sys.exit(f"error: cannot write {dst}: {small.geterror()}")


def fmt_int(v) -> str:
    return "–" if v is None else f"{int(v):,}"


def fmt_time(v) -> str:
    return "–" if v is None else (f"{v:,.0f}" if v >= 100 else f"{v:.2f}")


def scene_report(scene: str, runs: dict[str, Run], noise: Run, ref: Run, ref_settings: dict,
                 images: Path, doc_dir: Path, is_paper_scene: bool) -> list[str]:
    name = Path(scene).stem
    conv = runs["conventional"]
    lines = [f"## `{scene}`", ""]
    st = conv.stats
    lines += [f"{st['image']['width']} × {st['image']['height']} pixels, "
              f"device: {st['device']}.", ""]

    # ---- Table 1 rows ----
    cols = [(k, label + (f" ({fig})" if fig else "")) for k, label, fig, _ in ALL_CONFIGS]
    header = "| row | " + " | ".join(
        f"{label} — paper | measured" if is_paper_scene else label for _, label in cols) + " |"
    ncol = 2 * len(cols) if is_paper_scene else len(cols)
    lines += [header, "|---|" + "---|" * ncol]

    def row(title, measured, paper_key=None, fmt=fmt_int):
        cells = []
        for k, _ in cols:
            m = measured(runs[k].stats)
            if is_paper_scene:
                cells.append(fmt(PAPER.get(k, {}).get(paper_key)) if paper_key else "")
            cells.append(fmt(m))
        lines.append(f"| {title} | " + " | ".join(cells) + " |")

    row("caustic photons emitted", lambda s: s["photons"]["caustic"]["emitted"], "caustic_emitted")
    row("global photons emitted", lambda s: s["photons"]["global"]["emitted"], "global_emitted")
    row("caustic photons stored", lambda s: s["photons"]["caustic"]["stored"], "caustic_stored")
    row("global photons stored (all diffuse hits)", lambda s: s["photons"]["global"]["stored"])
    row("global photons used for indirect light", lambda s: s["photons"]["indirect_used"],
        "global_stored")
    row("photon cells refined (caustic + global)",
        lambda s: s["photons"]["caustic"]["refined_cells"] + s["photons"]["global"]["refined_cells"])
    row("pixels oversampled for the light", lambda s: s["pixels"]["light_oversampled"], "light")
    row("pixels supersampled for AA", lambda s: s["pixels"]["aa_supersampled"], "aa")
    row("time [s]", lambda s: s["time_s"]["total"], "time", fmt_time)
    t0 = conv.stats["time_s"]["total"]
    p0 = PAPER["conventional"]["time"]
    cells = []
    for k, _ in cols:
        if is_paper_scene:
            cells.append(f"{p0 / PAPER[k]['time']:.1f}×" if k in PAPER else "–")
        cells.append(f"{t0 / runs[k].stats['time_s']['total']:.1f}×")
    lines.append("| speed-up over conventional | " + " | ".join(cells) + " |")
    lines += ["", "The paper counts as \"global photons stored\" what apm-engine keeps for "
              "indirect light (photons with at least one diffuse bounce behind them); "
              "apm-engine also stores the first diffuse hits (direct light, for the "
              "viewer and the energy checks).", ""]

    # ---- Stage times ----
    stages = ["kernel_build", "bvh", "photon_trace", "kdtree", "eye_kernels", "gathers",
              "output", "total"]
    lines += ["Stage times [s]:", "",
              "| configuration | " + " | ".join(stages) + " | eye / shadow / photon rays |",
              "|---|" + "---|" * (len(stages) + 1)]
    for k, label in cols:
        s = runs[k].stats
        r = s["rays"]
        lines.append(f"| {label} | " + " | ".join(f"{s['time_s'].get(x, 0):.2f}" for x in stages)
                     + f" | {r['eye']:,} / {r['shadow']:,} / {r['photon']:,} |")
    lines.append("")

    # ---- Image quality ----
    floor_flip = metrics.mean_flip(noise.image, conv.image)[0]
    floor_rel = metrics.relative_mse(noise.image, conv.image)
    lines += ["Image quality. Reference: the unbiased path tracer, " + describe(ref_settings)
              + f" (cached); its own noise adds about {reference_noise(ref):.5f} to every "
              "relMSE below. Relative MSE is mean((x − r)² / (r² + 0.01)); FLIP is NVIDIA's "
              "HDR-FLIP (flip-evaluator).", "",
              "| configuration | relMSE vs reference | RMSE vs reference | mean FLIP vs reference "
              "| mean FLIP vs conventional | relMSE vs conventional |",
              "|---|---|---|---|---|---|"]
    quality = {}
    for k, label in cols + [("noise", "conventional, another seed (noise floor)")]:
        run = noise if k == "noise" else runs[k]
        c = metrics.compare(run.image, ref.image)
        fc = metrics.mean_flip(run.image, conv.image)[0]
        rc = metrics.relative_mse(run.image, conv.image)
        quality[k] = (c, fc, rc)
        lines.append(f"| {label} | {c.relative_mse:.5f} | {c.rmse:.5f} | {c.flip:.4f} | "
                     + ("–" if k == "conventional" else f"{fc:.4f}") + " | "
                     + ("–" if k == "conventional" else f"{rc:.5f}") + " |")
    lines.append("")

    # ---- Targets (reported, never asserted) ----
    ad = runs["ad_all"].stats["time_s"]["total"]
    speed = t0 / ad
    rel_ratio = quality["ad_all"][0].relative_mse / quality["conventional"][0].relative_mse
    flip_gap = quality["ad_all"][1] - floor_flip
    lines += ["Targets (issue 6):", "",
              f"- speed-up of AD everywhere over conventional: **{speed:.1f}×** "
              f"(target ≥ 128×: {'met' if speed >= 128 else f'missed by {128 / speed:.1f}×'}).",
              f"- relative MSE against the reference, AD everywhere / conventional: "
              f"**{rel_ratio:.2f}** (target ≤ 1.25: {'met' if rel_ratio <= 1.25 else 'missed'}).",
              f"- mean FLIP of AD everywhere against conventional: {quality['ad_all'][1]:.4f}; "
              f"conventional seed-to-seed FLIP {floor_flip:.4f} (relMSE {floor_rel:.5f}): "
              f"gap **{flip_gap:+.4f}** (target ≤ +0.01: {'met' if flip_gap <= 0.01 else 'missed'}).",
              ]
    cache_gap = quality["ad_all_cache"][1] - floor_flip
    lines += [f"- the extra row, AD everywhere + cache: FLIP against conventional "
              f"{quality['ad_all_cache'][1]:.4f}, gap **{cache_gap:+.4f}** (target ≤ +0.01: "
              f"{'met' if cache_gap <= 0.01 else 'missed'}); relMSE against the reference "
              f"{quality['ad_all_cache'][0].relative_mse:.5f} (AD everywhere: "
              f"{quality['ad_all'][0].relative_mse:.5f}).", ""]

    # ---- Thumbnails ----
    images.mkdir(parents=True, exist_ok=True)
    cells, heads = [], []
    for k, label in cols + [("reference", "reference")]:
        src = ref.exr if k == "reference" else runs[k].exr
        dst = images / f"{name}_{k}.png"
        thumbnail(src.with_suffix(".png"), dst, 150)
        heads.append(label)
        cells.append(f"![{label}]({dst.relative_to(doc_dir).as_posix()})")
    diff = images / f"{name}_flip_ad_all_vs_conventional.png"
    metrics.write_difference(diff, runs["ad_all"].image, conv.image)
    small_diff = images / f"{name}_flip_small.png"
    thumbnail(diff, small_diff, 150)
    diff.unlink()
    heads.append("FLIP: AD everywhere vs conventional")
    cells.append(f"![FLIP]({small_diff.relative_to(doc_dir).as_posix()})")
    lines += ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads),
              "| " + " | ".join(cells) + " |", ""]
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=".venv/bin/python -m apm.table1", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", action="append",
                        help="scene file (repeatable; default: scenes/cornell.yaml and "
                             "scenes/many_spheres.yaml)")
    parser.add_argument("--set", action="append", default=[], help="override for every render")
    parser.add_argument("--out", default="out/table1", help="folder for the renders")
    parser.add_argument("--doc", help="the report to write (default OUT/TABLE1.md; "
                                      "docs/TABLE1.md is the committed one)")
    parser.add_argument("--reference-spp", type=int, default=1024,
                        help="samples per pixel of the path-traced reference (default 1024)")
    parser.add_argument("--fresh-reference", action="store_true",
                        help="re-render the reference even if cached")
    args = parser.parse_args(argv)
    sets = parse_sets(args.set)
    scenes = args.scene or ["scenes/cornell.yaml", "scenes/many_spheres.yaml"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = Path(args.doc) if args.doc else out / "TABLE1.md"
    doc.parent.mkdir(parents=True, exist_ok=True)
    images = doc.parent / "images" / doc.stem.lower()

    lines = ["# Table 1, reproduced", "",
             f"Generated by `{' '.join([parser.prog] + (argv if argv is not None else sys.argv[1:]))}`"
             f" on {datetime.date.today().isoformat()}. Every figure below comes from "
             "the stats JSON of a render made by that run; times are wall-clock seconds "
             "of one render each, after an untimed render of the same configuration (so "
             "that PoCL's compile-on-first-launch is cached and not timed), on a shared "
             "2-core machine (±30 % between runs), so compare within this page only.", ""]
    notes = ROOT / "docs" / "TABLE1_NOTES.md"
    for scene in scenes:
        name = Path(scene).stem
        print(f"table1: {scene}", file=sys.stderr)
        ref_settings = reference_settings(args.reference_spp)
        key = reference_key(scene, sets, ref_settings)
        ref_exr = out / f"{name}_reference_{key}.exr"
        if args.fresh_reference or not (ref_exr.is_file() and ref_exr.with_suffix(".png").is_file()):
            print("table1:   reference (cached afterwards)", file=sys.stderr)
            ref = render(scene, ref_exr, ref_settings, sets)
        else:
            ref = Run("reference", ref_exr, json.loads(ref_exr.with_suffix(".stats.json").read_text()),
                      metrics.read_rgb(ref_exr))
        runs = {}
        for k, _, _, extra in ALL_CONFIGS:
            print(f"table1:   {k}", file=sys.stderr)
            # PoCL compiles each kernel for its launch sizes on the first launch and
            # caches it on disk: an untimed first render keeps that out of the times.
            render(scene, out / f"{name}_{k}_warmup.exr", dict(extra, seed=1), sets)
            runs[k] = render(scene, out / f"{name}_{k}.exr", dict(extra, seed=1), sets)
        noise = render(scene, out / f"{name}_conventional_seed2.exr",
                       dict(mode="conventional", seed=2), sets)
        lines += scene_report(scene, runs, noise, ref, ref_settings, images, doc.parent,
                              is_paper_scene=name == "cornell")
    if notes.is_file():
        lines += [notes.read_text().rstrip(), ""]
    tmp = doc.with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(doc)
    print(f"table1: wrote {doc}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
