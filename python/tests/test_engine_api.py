"""The Python API (docs/PYTHON.md) against the command line: the same image bit for bit,
the same layers, stats and output files for the same render; SceneError's location;
cancelling from the progress callback (and Ctrl-C) without leaving a thread behind."""

import _thread
import hashlib
import json
import os
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "cornell.yaml"
ENGINE = Path(os.environ.get("APM_ENGINE_EXE", ROOT / "build" / "engine" / "apm-engine"))
# Small and quick, every stage still on (photons, AD light sampling, AA).
SMALL = {"image.width": 60, "image.height": 90, "photons.global": 20000,
         "photons.caustic": 4000, "adaptive.global": 5000, "adaptive.caustic": 1000}

try:
    import apm
    from apm import _engine  # noqa: F401
except ImportError as err:
    if os.environ.get("APM_REQUIRE_ENGINE_MODULE"):
        raise  # the build made it: a failed import is a failure
    pytest.skip(f"apm._engine not built ({err})", allow_module_level=True)


def cli(*args, cwd=ROOT):
    run = subprocess.run([str(ENGINE), *map(str, args)], capture_output=True, text=True,
                         cwd=cwd)
    return run


def cli_render(out: Path, *extra):
    sets = [a for k, v in SMALL.items() for a in ("--set", f"{k}={v}")]
    run = cli("render", SCENE, "-o", out, "-o", out.with_suffix(".png"), "--quiet", *sets,
              *extra)
    assert run.returncode == 0, run.stderr
    return json.loads(out.with_suffix(".stats.json").read_text())


def read_exr_channels(path: Path) -> dict[str, np.ndarray]:
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    spec = inp.spec()
    pixels = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
    inp.close()
    pixels = np.asarray(pixels).reshape(spec.height, spec.width, spec.nchannels)
    return {name: pixels[..., i] for i, name in enumerate(spec.channelnames)}


def exr_header(path: Path) -> dict:
    """The EXR's header attributes less DateTime (the second it was written)."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    spec = inp.spec()
    header = {a.name: spec.getattribute(a.name) for a in spec.extra_attribs}
    inp.close()
    header.pop("DateTime", None)
    assert "apm:settings" in header  # the engine's own attributes are there
    return header


def beauty(exr: dict[str, np.ndarray]) -> np.ndarray:
    return np.stack([exr["R"], exr["G"], exr["B"]], axis=-1)


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def without_times(stats: dict) -> dict:
    """The stats less what differs between two runs of one render: times, the output
    manifest (it names the files), and the memory that happened to be available."""
    s = json.loads(json.dumps(stats))
    s.pop("time_s", None)
    s.pop("outputs", None)
    for key in [k for k in s.get("progressive", {}) if "second" in k or "time" in k]:
        del s["progressive"][key]  # the passes' durations
    return s


@pytest.fixture(scope="module")
def same_render(tmp_path_factory):
    """One render by the command line and by the API, with the same seed and threads."""
    tmp = tmp_path_factory.mktemp("same")
    stats = cli_render(tmp / "cli.exr", "--seed", 3, "--threads", 2)
    r = apm.render(apm.load(SCENE, SMALL), seed=3, threads=2)
    return tmp, stats, r


def test_image_is_the_command_lines_bit_for_bit(same_render):
    tmp, _, r = same_render
    exr = read_exr_channels(tmp / "cli.exr")
    assert r.image.shape == (90, 60, 3) and r.image.dtype == np.float32
    assert np.array_equal(r.image, beauty(exr))
    assert r.image.mean() > 0.01  # a lit room, not an empty frame


def test_layers_match_the_exr(same_render):
    tmp, _, r = same_render
    exr = read_exr_channels(tmp / "cli.exr")
    assert set(r.layers) == {"beauty", "direct", "caustic", "indirect", "refine.aa",
                             "refine.shade", "refine.shadow", "refine.highlight",
                             "refine.indirect", "photons.density", "variance"}
    for name, data in r.layers.items():
        if data.ndim == 3:
            prefix = "" if name == "beauty" else name + "."
            want = np.stack([exr[prefix + c] for c in "RGB"], axis=-1)
        else:
            want = exr[name]
        assert data.shape[:2] == (90, 60), name
        assert np.array_equal(data, want), name
    assert r.layers["refine.aa"].max() == 1  # adaptive AA split some pixels


def test_stats_match_the_command_lines(same_render):
    _, stats, r = same_render
    assert without_times(r.stats) == without_times(stats)
    assert set(r.stats["time_s"]) == set(stats["time_s"]) - {"output"}


def test_write_is_the_command_lines_output_set(same_render):
    tmp, stats, r = same_render
    r.write(tmp / "api.exr", tmp / "api.png")
    # The same EXR (every channel, every header attribute but the time it was written)
    # and, byte for byte, the same PNG preview.
    api, want = read_exr_channels(tmp / "api.exr"), read_exr_channels(tmp / "cli.exr")
    assert list(api) == list(want)
    assert all(np.array_equal(api[c], want[c]) for c in want)
    assert exr_header(tmp / "api.exr") == exr_header(tmp / "cli.exr")
    assert sha256(tmp / "api.png") == sha256(tmp / "cli.png")
    written = json.loads((tmp / "api.stats.json").read_text())
    assert written["outputs"]["api.exr"]["sha256"] == sha256(tmp / "api.exr")
    assert without_times(written) == without_times(stats)
    assert not list(tmp.glob(".*apm-tmp*"))  # every temporary renamed


def test_arrays_view_the_frame_without_a_copy(same_render):
    _, _, r = same_render
    image = r.image
    assert np.shares_memory(image, r.layers["beauty"])
    assert not image.flags.writeable
    del r  # the array keeps the frame alive
    assert np.isfinite(image).all()


def test_scene_error_carries_the_location(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("image: {width: 20, height: 20}\ncamera:\n  fov: 70\n  positon: [0, 1, 2]\n")
    with pytest.raises(apm.SceneError) as info:
        apm.load(bad)
    e = info.value
    assert (e.file, e.line, e.column) == (str(bad), 4, 3)
    assert "positon" in e.message and not e.message.startswith(str(bad))
    # The command line's error line, word for word.
    run = cli("info", bad)
    assert run.returncode == 1
    assert run.stderr.strip() == f"error: {e}"


def test_scene_error_of_an_override_and_of_a_dict():
    with pytest.raises(apm.SceneError) as info:
        apm.load(SCENE, {"image.width": -5})
    assert info.value.file == "" and info.value.message.startswith("--set image.width=-5")
    with pytest.raises(apm.SceneError) as info:
        apm.load({"image": {"width": "wide"}})
    assert info.value.file == "<dict>" and info.value.line == 3


def test_dict_renders_like_its_file(tmp_path):
    scene = {"image": {"width": 16, "height": 12},
             "camera": {"position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 40},
             "materials": {"white": {"type": "diffuse", "albedo": 0.7}},
             "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1,
                         "material": "white"}],
             "lights": [{"type": "point", "position": [2, 2, 3], "intensity": 20}],
             "photons": {"caustic": 100, "global": 2000}}
    path = tmp_path / "scene.yaml"
    path.write_text(json.dumps(scene))  # JSON is YAML
    a = apm.render(scene, mode="conventional")
    b = apm.render(path, mode="conventional")
    assert np.array_equal(a.image, b.image) and a.image.max() > 0


def tasks() -> int:
    return len(os.listdir("/proc/self/task"))


class Stop(Exception):
    pass


def test_cancel_from_the_callback_leaves_no_thread():
    scene = apm.load(SCENE, SMALL)
    first = apm.render(scene, mode="conventional")  # PoCL's and TBB's pools exist now
    before = (threading.active_count(), tasks())
    calls = []

    def progress(fraction, stage):
        calls.append((fraction, stage))
        if len(calls) == 3:
            raise Stop("enough")

    with pytest.raises(Stop, match="enough"):
        apm.render(scene, mode="conventional", progress=progress)
    assert len(calls) == 3  # nothing ran past the point that raised
    assert (threading.active_count(), tasks()) == before
    again = apm.render(scene, mode="conventional")  # a render after a cancel works
    assert np.array_equal(again.image, first.image)


def test_progress_reports_fractions_and_stages():
    seen = []
    apm.render(apm.load(SCENE, SMALL), progress=lambda f, stage: seen.append((f, stage)))
    fractions = [f for f, _ in seen if f is not None]
    assert fractions and all(0 <= f <= 1 for f in fractions)
    assert any(isinstance(s, str) and s for _, s in seen)


def test_the_gil_is_released_while_rendering():
    """A Python thread counts while the engine renders. The switch interval is so long
    that the main thread never has to hand the GIL over: the counter moves during the
    render only if the engine lets go of it."""
    import sys
    import time

    scene = apm.load(SCENE, SMALL)
    count, stop = 0, False

    def count_up():
        nonlocal count
        while not stop:
            count += 1
            time.sleep(0.001)  # hands the GIL back to the main thread at once

    interval = sys.getswitchinterval()
    thread = threading.Thread(target=count_up)
    thread.start()
    try:
        sys.setswitchinterval(1000)
        before = count
        apm.render(scene, mode="conventional")
        during = count - before
    finally:
        sys.setswitchinterval(interval)
        stop = True
        thread.join()
    assert during > 0


def test_ctrl_c_cancels():
    def progress(fraction, stage):
        _thread.interrupt_main()  # what Ctrl-C does: SIGINT's flag for the main thread

    with pytest.raises(KeyboardInterrupt):
        apm.render(apm.load(SCENE, SMALL), progress=progress)


def test_progressive_passes_as_the_command_lines(tmp_path):
    stats = cli_render(tmp_path / "cli.exr", "--passes", 2, "--mode", "conventional")
    r = apm.render(apm.load(SCENE, SMALL), passes=2, mode="conventional")
    assert r.stats["progressive"]["passes"] == 2
    assert np.array_equal(r.image, beauty(read_exr_channels(tmp_path / "cli.exr")))
    assert without_times(r.stats) == without_times(stats)


def test_compare_is_the_metrics():
    r = apm.render(apm.load(SCENE, SMALL), mode="conventional")
    same = apm.compare(r, r)
    assert same["relative_mse"] == 0 and same["flip"] == pytest.approx(0, abs=1e-6)
    brighter = r.image * np.float32(1.1)
    ref = r.image.astype(np.float64)
    want = np.mean((brighter.astype(np.float64) - ref) ** 2 / (ref ** 2 + 0.01))
    got = apm.compare(brighter, r)
    assert got["relative_mse"] == pytest.approx(want, rel=1e-12)
    assert got["flip"] > 0
