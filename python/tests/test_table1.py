"""The metrics against hand-computed values, and the Table 1 command end to end at a
tiny size (every row, a parseable report)."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from apm import metrics

ROOT = Path(__file__).resolve().parents[2]


def test_relative_mse_and_rmse_by_hand():
    ref = np.array([[[1.0, 0.0, 2.0]]])
    test = np.array([[[1.5, 0.1, 2.0]]])
    # (0.25 / 1.01 + 0.01 / 0.01 + 0) / 3
    assert metrics.relative_mse(test, ref) == pytest.approx((0.25 / 1.01 + 1.0) / 3)
    assert metrics.rmse(test, ref) == pytest.approx(np.sqrt((0.25 + 0.01) / 3))
    with pytest.raises(ValueError):
        metrics.rmse(test, np.zeros((2, 1, 3)))


def test_flip_is_zero_for_identical_and_grows_with_error():
    rng = np.random.default_rng(0)
    ref = rng.uniform(0.1, 1.0, size=(32, 32, 3))
    assert metrics.mean_flip(ref, ref)[0] == pytest.approx(0.0, abs=1e-6)
    small = metrics.mean_flip(ref * 1.05, ref)[0]
    large = metrics.mean_flip(ref * 1.5, ref)[0]
    assert 0 < small < large


def test_exr_round_trip_and_compare_cli(tmp_path):
    import OpenImageIO as oiio

    img = np.zeros((4, 6, 3), np.float32)
    img[..., 0] = 0.5
    for name, data in (("a.exr", img), ("b.exr", img * 2)):
        out = oiio.ImageOutput.create(str(tmp_path / name))
        out.open(str(tmp_path / name), oiio.ImageSpec(6, 4, 3, oiio.FLOAT))
        out.write_image(data)
        out.close()
    np.testing.assert_array_equal(metrics.read_rgb(tmp_path / "a.exr"), img)
    run = subprocess.run([sys.executable, "-m", "apm.compare", str(tmp_path / "a.exr"),
                          str(tmp_path / "b.exr"), "--json", "--diff", str(tmp_path / "d.png")],
                         capture_output=True, text=True, cwd=ROOT / "python")
    assert run.returncode == 0, run.stderr
    # Channel R: (0.5 - 1)^2 / (1 + 0.01); G, B: 0.
    result = json.loads(run.stdout)
    assert result["relative_mse"] == pytest.approx(0.25 / 1.01 / 3)
    assert result["rmse"] == pytest.approx(np.sqrt(0.25 / 3))
    assert (tmp_path / "d.png").stat().st_size > 0
    bad = subprocess.run([sys.executable, "-m", "apm.compare", str(tmp_path / "nope.exr"),
                          str(tmp_path / "b.exr")], capture_output=True, text=True,
                         cwd=ROOT / "python")
    assert bad.returncode != 0 and bad.stderr.startswith("error:")


def test_table1_end_to_end_tiny(tmp_path):
    # Table 1 renders in-process through apm.render (docs/PYTHON.md).
    try:
        import apm._engine  # noqa: F401
    except ImportError:
        if os.environ.get("APM_REQUIRE_ENGINE_MODULE"):
            raise
        pytest.skip("apm._engine not built")
    doc = tmp_path / "docs" / "TABLE1.md"
    sets = ["image.width=24", "image.height=36", "photons.global=4000", "photons.caustic=400",
            "adaptive.global=1000", "adaptive.caustic=100", "sampling.light_samples=4",
            "sampling.aa=2"]
    cmd = [sys.executable, "-m", "apm.table1", "--scene", str(ROOT / "scenes/cornell.yaml"),
           "--out", str(tmp_path / "out"), "--doc", str(doc)]
    for s in sets:
        cmd += ["--set", s]
    run = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT / "python")
    assert run.returncode == 0, run.stderr
    text = doc.read_text()
    for row in ("caustic photons emitted", "global photons emitted", "caustic photons stored",
                "pixels oversampled for the light", "pixels supersampled for AA", "time [s]",
                "speed-up over conventional", "relMSE vs reference", "noise floor"):
        assert row in text, row
    # Every configuration rendered: the measured AA column of "AD everywhere" is the
    # last cell of its row, and conventional supersamples all 24 x 36 pixels.
    aa = next(l for l in text.splitlines() if l.startswith("| pixels supersampled for AA"))
    cells = [c.strip() for c in aa.strip("|").split("|")]
    assert cells[2] == f"{24 * 36:,}"
    assert int(cells[-1].replace(",", "")) < 24 * 36
    # The thumbnails it links exist.
    for link in re.findall(r"\]\((images/[^)]+)\)", text):
        assert (doc.parent / link).is_file(), link
    # The reference is cached: a second run does not render it again.
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT / "python")
    assert again.returncode == 0 and "reference (cached afterwards)" not in again.stderr
