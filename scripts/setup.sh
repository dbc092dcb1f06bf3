#!/usr/bin/env bash
# Installs whatever is missing (Debian 12 packages, the project venv) and builds
# apm-engine in Release into build/. Idempotent: a second run only rebuilds what changed.
# --bench also installs what the benchmarks alone need (tests/bench/): Mitsuba 3, which
# runs on Debian's LLVM 19 (DRJIT_LIBLLVM_PATH, set by the benchmark scripts).
set -euo pipefail
cd "$(dirname "$0")/.."
bench=0
for arg in "$@"; do
    case "$arg" in
    --bench) bench=1 ;;
    *)
        echo "setup: unknown option $arg (expected --bench)" >&2
        exit 2
        ;;
    esac
done

packages=(
    build-essential cmake pkg-config python3 python3-venv python3-dev
    pocl-opencl-icd ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers clinfo
    libembree-dev libnanoflann-dev libopenimageio-dev openimageio-tools libyaml-cpp-dev
    libglfw3-dev libimgui-dev libstb-dev libgtest-dev xvfb xauth libgl1-mesa-dri
    libcli11-dev nlohmann-json3-dev libfmt-dev libassimp-dev clang-format
    libspdlog-dev libtbb-dev clang time libssl-dev pybind11-dev libpugixml-dev
)
((bench)) && packages+=(libllvm19)
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
        missing+=("$p")
done
if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# pyopencl, numpy, pytest for the kernel tests, Dask for apm.distributed, in a project venv.
if [ ! -x .venv/bin/python ] ||
    ! .venv/bin/python -c "import pyopencl, numpy, pytest, OpenImageIO, flip_evaluator, distributed" 2>/dev/null; then
    echo "setup: creating .venv" >&2
    python3 -m venv .venv
    .venv/bin/pip install -q --disable-pip-version-check -r python/requirements.txt
fi

if ((bench)) && ! .venv/bin/python -c "import mitsuba, matplotlib" 2>/dev/null; then
    echo "setup: installing the benchmark packages" >&2
    .venv/bin/pip install -q --disable-pip-version-check -r python/requirements-bench.txt
fi

# Make the apm package importable from the venv (python -m apm.table1, the tests, the
# Python API of docs/PYTHON.md): python/apm, and the build's compiled apm._engine in
# build/python/apm (python/apm/__init__.py joins the two).
site=$(.venv/bin/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
pth=$(printf '%s\n%s' "$PWD/python" "$PWD/build/python")
[ -f "$site/apm.pth" ] && [ "$(cat "$site/apm.pth")" = "$pth" ] ||
    echo "$pth" >"$site/apm.pth"

jobs=$(nproc)
if [ ! -f build/CMakeCache.txt ]; then
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DAPM_PYTHON="$PWD/.venv/bin/python" >/dev/null
fi
cmake --build build -j "$jobs" 2>&1 | grep -vE '^\[ *[0-9]+%\]|^-- ' || true
test "${PIPESTATUS[0]}" -eq 0
# Compile every kernel once now (both kernel caches, docs/PERFORMANCE.md), not in the
# first render.
echo "setup: compiling the kernels (a minute the first time)" >&2
scripts/warm_kernels.sh build/engine/apm-engine
echo "setup: done. Render: build/engine/apm-engine render scenes/cornell.yaml -o out/cornell.exr;" \
    "view: build/viewer/apm-viewer out/cornell.exr" >&2
echo "setup: cmake --install build --prefix ~/.local puts both in ~/.local/bin (put that on PATH)" >&2
