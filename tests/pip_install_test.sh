#!/usr/bin/env bash
# pip_install (tests/CMakeLists.txt): `pip install SOURCE` into a fresh venv in WORK, then,
# outside the source tree, import apm and render a small Cornell box with it.
# Usage: pip_install_test.sh SOURCE WORK PYTHON
set -euo pipefail
src=$1 work=$2 python=$3
mkdir -p "$work"
rm -rf "$work/venv"
"$python" -m venv "$work/venv"
# Two compile jobs (the shared 2-core machine) and ccache, unless the caller sets them;
# scikit-build-core passes CMAKE_ARGS on to CMake.
export CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-2}
if [ -z "${CMAKE_ARGS:-}" ] && command -v ccache >/dev/null; then
    export CMAKE_ARGS="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache"
fi
"$work/venv/bin/pip" install -q --disable-pip-version-check "$src" -Cbuild-dir="$work/build"
cd "$work"
"$work/venv/bin/python" - "$src/scenes/cornell.yaml" <<'PY'
import sys
from pathlib import Path

import numpy as np

import apm
from apm import _engine

site = Path(sys.prefix).resolve()
assert Path(apm.__file__).resolve().is_relative_to(site), apm.__file__
assert Path(_engine.__file__).resolve().is_relative_to(site), _engine.__file__
r = apm.render(apm.load(sys.argv[1], {"image.width": 30, "image.height": 45,
                                      "photons.global": 5000, "photons.caustic": 1000}),
               mode="conventional")
assert r.image.shape == (45, 30, 3) and np.isfinite(r.image).all() and r.image.mean() > 0.01
assert r.stats["image"] == {"width": 30, "height": 45}, r.stats["image"]
r.write("out/pip.exr")
assert Path("out/pip.stats.json").is_file()
# The image library the write loaded is the package's own, not the build tree's.
maps = Path("/proc/self/maps").read_text().splitlines()
image_io = {m.split()[-1] for m in maps if m.endswith("/libapm_image_io.so")}
assert image_io and all(Path(p).resolve().is_relative_to(site) for p in image_io), image_io
print(f"pip_install: apm {_engine.version()} from {apm.__file__}: rendered "
      f"{r.image.shape[1]} x {r.image.shape[0]}, mean {r.image.mean():.4f}")
PY
