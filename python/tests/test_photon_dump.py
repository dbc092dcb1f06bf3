"""The photon dump (docs/OUTPUTS.md, "x.photons.ply") read with plain NumPy, a reader
independent of the engine's: the header is standard PLY, the counts are the stats', and
the photons, projected with the EXR's worldToNDC, give the photons.density layer."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
W, H = 40, 60
VERTEX = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("normal_oct", "<u4"),
          ("power_r", "<f4"), ("power_g", "<f4"), ("power_b", "<f4"), ("info", "<u4")]
PLY_TYPES = {"float": "<f4", "uint": "<u4"}


def read_ply(path: Path):
    """(comments, vertex property names, vertices) of a binary little-endian PLY."""
    raw = path.read_bytes()
    end = raw.index(b"end_header\n") + len(b"end_header\n")
    lines = raw[:end].decode("ascii").splitlines()
    assert lines[0] == "ply" and lines[1] == "format binary_little_endian 1.0"
    comments, props, n = [], [], None
    for line in lines[2:-1]:
        words = line.split()
        if words[0] == "comment":
            comments.append(words[1:])
        elif words[0] == "element":
            assert words[1] == "vertex" and n is None
            n = int(words[2])
        elif words[0] == "property":
            props.append((words[2], PLY_TYPES[words[1]]))
        else:
            raise AssertionError(line)
    assert len(raw) == end + n * np.dtype(props).itemsize
    return comments, props, np.frombuffer(raw, np.dtype(props), n, end)


def decode_oct(code: np.ndarray) -> np.ndarray:
    px = (code & 0xFFFF) / 65535.0 * 2 - 1
    py = (code >> 16) / 65535.0 * 2 - 1
    z = 1 - np.abs(px) - np.abs(py)
    sx, sy = np.where(px >= 0, 1.0, -1.0), np.where(py >= 0, 1.0, -1.0)
    fold = z < 0
    px, py = (np.where(fold, (1 - np.abs(py)) * sx, px),
              np.where(fold, (1 - np.abs(px)) * sy, py))
    n = np.stack([px, py, z], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


@pytest.fixture(scope="module")
def render(tmp_path_factory):
    engine = os.environ.get("APM_ENGINE_EXE", str(ROOT / "build" / "engine" / "apm-engine"))
    if not Path(engine).is_file():
        pytest.skip("apm-engine not built")
    out = tmp_path_factory.mktemp("dump")
    cmd = [engine, "render", str(ROOT / "scenes" / "cornell.yaml"), "-o", str(out / "x.exr"),
           "--dump-photons", "--quiet", "--set", f"image.width={W}", "--set", f"image.height={H}",
           "--set", "adaptive.global=2000", "--set", "adaptive.caustic=500",
           # The global map's own estimate: indirect_used counts the photons it reads.
           "--set", "indirect=direct"]
    run = subprocess.run(cmd, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in out.iterdir()) == ["x.exr", "x.photons.ply", "x.stats.json"]
    return out, json.loads((out / "x.stats.json").read_text())


def test_header_counts_and_values(render):
    out, stats = render
    comments, props, v = read_ply(out / "x.photons.ply")
    assert props == VERTEX
    counts = {c[0]: int(c[1]) for c in comments if len(c) == 2}
    assert counts["caustic"] == stats["photons"]["caustic"]["stored"] > 0
    assert counts["global"] == stats["photons"]["global"]["stored"] > 0
    assert len(v) == counts["caustic"] + counts["global"]
    caustic, global_ = v[:counts["caustic"]], v[counts["caustic"]:]
    pos = np.stack([v["x"], v["y"], v["z"]], axis=-1)
    power = np.stack([v["power_r"], v["power_g"], v["power_b"]], axis=-1)
    assert np.isfinite(pos).all() and np.isfinite(power).all()
    assert (power >= 0).all() and (power.sum(axis=1) > 0).all()
    # Every stored photon is at a hit, after at least one bounce for a caustic one
    # (it came through the glass or the mirror: the specular bit, 0x200).
    assert ((caustic["info"] & 0x200) != 0).all()
    # A global photon stored with a diffuse bounce behind it counts as indirect light.
    assert int(((global_["info"] & 0x100) != 0).sum()) == stats["photons"]["indirect_used"]
    n = decode_oct(v["normal_oct"])
    assert np.allclose(np.linalg.norm(n, axis=1), 1)


def test_projected_with_world_to_ndc_they_are_the_density_layer(render):
    import OpenImageIO as oiio

    out, _ = render
    _, _, v = read_ply(out / "x.photons.ply")
    inp = oiio.ImageInput.open(str(out / "x.exr"))
    spec = inp.spec()
    density = np.asarray(inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)).reshape(
        H, W, spec.nchannels)[..., list(spec.channelnames).index("photons.density")]
    inp.close()
    w2c = np.array(spec.getattribute("worldToCamera"), np.float64).reshape(4, 4)
    w2n = np.array(spec.getattribute("worldToNDC"), np.float64).reshape(4, 4)
    p = np.stack([v["x"], v["y"], v["z"], np.ones(len(v))], axis=-1).astype(np.float64)
    cam, ndc = p @ w2c, p @ w2n  # row vectors (Imath)
    front = cam[:, 2] > 0  # camera space: +z forward
    x = ndc[front, 0] / ndc[front, 3] * W
    y = ndc[front, 1] / ndc[front, 3] * H
    inside = (x >= 0) & (x < W) & (y >= 0) & (y < H)
    count = np.zeros((H, W))
    np.add.at(count, (np.floor(y[inside]).astype(int), np.floor(x[inside]).astype(int)), 1)
    assert count.sum() > 100
    # float32 (engine) against float64 here: a photon on a pixel edge may fall either way.
    assert abs(count.sum() - density.sum()) <= 1e-3 * density.sum()
    assert np.abs(count - density).sum() <= 2e-3 * density.sum()
