"""apm.distributed (docs/SCALING.md) on a LocalCluster of single-threaded worker
processes: its N passes are the single-process `apm-engine render --passes N` bit for bit;
a frame sweep is the single renders; a worker killed mid-run (the KILL_PASS hook) costs no
pass when Dask may reschedule, and exactly the lost passes when it may not; the device
chosen among two PoCL devices is the one the stats name."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "cornell.yaml"
ENGINE = Path(os.environ.get("APM_ENGINE_EXE", ROOT / "build" / "engine" / "apm-engine"))
# Adaptive mode with every stage on, small enough for a second per pass.
SMALL = {"image.width": 40, "image.height": 60, "photons.global": 8000,
         "photons.caustic": 2000, "adaptive.global": 2000, "adaptive.caustic": 500}
PASSES = 4

try:
    import apm
    from apm import _engine
except ImportError as err:
    if os.environ.get("APM_REQUIRE_ENGINE_MODULE"):
        raise
    pytest.skip(f"apm._engine not built ({err})", allow_module_level=True)
distributed = pytest.importorskip("distributed")
import apm.distributed as ad  # noqa: E402


def local_cluster(**kw):
    return distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                    dashboard_address=None, **kw)


@pytest.fixture(scope="module")
def client():
    with local_cluster() as cluster, distributed.Client(cluster) as c:
        yield c


def read_exr(path: Path) -> dict[str, np.ndarray]:
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    spec = inp.spec()
    pixels = np.asarray(inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT))
    inp.close()
    pixels = pixels.reshape(spec.height, spec.width, spec.nchannels)
    return {name: pixels[..., i] for i, name in enumerate(spec.channelnames)}


@pytest.fixture(scope="module")
def cli_passes(tmp_path_factory) -> dict[str, np.ndarray]:
    """The single-process render with both cores: apm-engine render --passes N."""
    out = tmp_path_factory.mktemp("cli") / "cli.exr"
    sets = [a for k, v in SMALL.items() for a in ("--set", f"{k}={v}")]
    run = subprocess.run([str(ENGINE), "render", str(SCENE), "-o", str(out), "--quiet",
                          "--passes", str(PASSES), *sets], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return read_exr(out)


def assert_bit_equal(a: dict[str, np.ndarray], b: dict[str, np.ndarray]):
    assert a.keys() == b.keys()
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def test_passes_equal_single_process_bit_for_bit(client, cli_passes, tmp_path,
                                                 monkeypatch):
    out = tmp_path / "dist.exr"
    checkpoints = []  # the passes in each checkpoint the driver wrote
    write = ad._engine_write

    def recorded(native, images, layers):
        checkpoints.append(json.loads(native.stats_json())["progressive"]["passes"])
        write(native, images, layers)

    monkeypatch.setattr(ad, "_engine_write", recorded)
    r = ad.render(SCENE, client, passes=PASSES, overrides=SMALL, output=out,
                  checkpoint_every=2)
    assert checkpoints == [2, 4]
    assert r.stats["progressive"]["passes"] == PASSES
    assert r.stats["distributed"]["pass_indices"] == list(range(1, PASSES + 1))
    assert r.stats["distributed"]["missing_passes"] == []
    assert r.stats["distributed"]["workers"] == 2
    assert_bit_equal(read_exr(out), cli_passes)
    written = json.loads(out.with_suffix(".stats.json").read_text())
    assert written["progressive"]["passes"] == PASSES


def test_frame_sweep_equals_single_renders(client, tmp_path):
    frames = [{"seed": 1}, {"seed": 2, "mode": "conventional"},
              {"seed": 3, "camera.fov": 50}]
    out = tmp_path / "sweep" / "f{frame}.exr"
    rs = ad.render_frames(SCENE, client, frames, overrides=SMALL, output=str(out))
    assert len(rs) == 3
    for i, (r, frame) in enumerate(zip(rs, frames)):
        single = apm.render(apm.load(SCENE, {**SMALL, **frame}))
        for name, layer in single.layers.items():
            assert np.array_equal(r.layers[name], layer), (i, name)
        assert np.array_equal(read_exr(tmp_path / "sweep" / f"f{i}.exr")["R"],
                              single.image[..., 0])
    assert not np.array_equal(rs[0].image, rs[1].image)


def kill_pass(monkeypatch, tmp_path, k: int):
    monkeypatch.setenv(ad.KILL_PASS, str(k))
    monkeypatch.setenv(ad.KILL_MARKER, str(tmp_path / "killed"))


def test_lost_worker_rescheduled_keeps_every_pass(monkeypatch, tmp_path, cli_passes):
    kill_pass(monkeypatch, tmp_path, 3)
    with local_cluster() as cluster, distributed.Client(cluster) as c:
        r = ad.render(SCENE, c, passes=PASSES, overrides=SMALL, output=tmp_path / "k.exr",
                      retries=1)
    assert (tmp_path / "killed").exists()  # the hook did kill a worker
    assert r.stats["distributed"]["pass_indices"] == list(range(1, PASSES + 1))
    assert_bit_equal(read_exr(tmp_path / "k.exr"), cli_passes)


def test_lost_worker_without_retries_keeps_the_passes_that_arrived(monkeypatch,
                                                                   tmp_path):
    import dask

    kill_pass(monkeypatch, tmp_path, 3)
    # Two identical PoCL devices: the workers render on the second one.
    monkeypatch.setenv("POCL_DEVICES", "pthread pthread")
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with local_cluster() as cluster, distributed.Client(cluster) as c:
            r = ad.render(SCENE, c, passes=PASSES, overrides=SMALL, retries=0,
                          device="1")
    assert (tmp_path / "killed").exists()
    d = r.stats["distributed"]
    assert 3 in d["missing_passes"] and 1 in d["pass_indices"]
    assert sorted(d["pass_indices"] + d["missing_passes"]) == list(range(1, PASSES + 1))
    assert d["passes"] == len(d["pass_indices"]) == r.stats["progressive"]["passes"]
    assert len(r.stats["progressive"]["pass_seconds"]) == d["passes"]
    assert r.stats["device_index"] == 1
    # The image is the mean of exactly those passes (NumPy, float64), each rendered
    # alone here with its seed and radii.
    scene = apm.load(SCENE, SMALL)
    stops = _engine.progressive_overrides(PASSES, -1.0)
    key = "test-single-passes"
    one = _engine.render_pass(scene._native, stops, key, 1, 0, 0, 0, "")
    r1 = (one.caustic_radius, one.global_radius)
    passes = [np.asarray(_engine.render_pass(scene._native, stops, key, i, *r1, 0,
                                             "").layer("beauty"), dtype=np.float64)
              for i in d["pass_indices"]]
    expected = np.mean(passes, axis=0)
    np.testing.assert_allclose(r.image, expected, rtol=1e-5, atol=1e-6)
    full = np.mean([np.asarray(_engine.render_pass(scene._native, stops, key, i, *r1, 0,
                                                   "").layer("beauty"), np.float64)
                    for i in range(1, PASSES + 1)], axis=0)
    assert not np.allclose(r.image, full, rtol=1e-5, atol=1e-6)  # a pass is missing



def test_time_budget_stops_after_whole_passes_in_index_order(client):
    r = ad.render(SCENE, client, time=1.0, overrides=SMALL)
    d = r.stats["distributed"]
    n = d["passes"]
    assert r.stats["progressive"]["stopped_by"] == "time"
    assert n >= 1 and d["pass_indices"] == list(range(1, n + 1))
    # The passes of `--time` are those of `--passes n` (a progressive plan from n = 2:
    # `--passes 1` is the plain render, with k-nearest estimates).
    if n >= 2:
        same = apm.render(apm.load(SCENE, SMALL), passes=n)
        assert np.array_equal(r.image, same.image)
