#!/usr/bin/env bash
# CI's sanitizer pass: a Debug build with AddressSanitizer and UndefinedBehaviorSanitizer
# in build-asan/, then every GoogleTest suite of the engine under them (about a minute of
# tests on 2 cores, so no subset). The viewer is off: its tests need X and its code is
# not what this pass is for. Run after scripts/setup.sh, which installs the packages.
set -euo pipefail
cd "$(dirname "$0")/.."

flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
if [ ! -f build-asan/CMakeCache.txt ]; then
    cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DAPM_BUILD_VIEWER=OFF \
        -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
        -DAPM_PYTHON="$PWD/.venv/bin/python" -DAPM_BUILD_PYTHON=OFF >/dev/null
fi
# The image library linked, not loaded on use (engine/CMakeLists.txt: LeakSanitizer and
# the TLS of libraries loaded by dlopen); also in a build-asan/ configured before.
cmake -S . -B build-asan -DAPM_IMAGE_IO_AT_START=ON >/dev/null
cmake --build build-asan -j "$(nproc)" --target scene_tests photon_tests output_tests \
    render_tests 2>&1 | grep -vE '^\[ *[0-9]+%\]|^-- ' || true
test "${PIPESTATUS[0]}" -eq 0

# A finding fails its test (ASan's and LSan's exit code; UBSan's through
# -fno-sanitize-recover), with a stack trace. Debian 12's PoCL runs clean under ASan but
# for what its LLVM leaks compiling kernels into a cold cache: suppressed by library, so
# that leaks of the engine's own still fail.
export ASAN_OPTIONS=detect_leaks=1
export LSAN_OPTIONS="suppressions=$PWD/scripts/ci_lsan_suppressions.txt:print_suppressions=0"
export UBSAN_OPTIONS=print_stacktrace=1
# The pytest suites and the Python module run in an interpreter without the sanitizers.
ctest --test-dir build-asan --output-on-failure -j2 -E '^pytest_kernels$' -LE python
