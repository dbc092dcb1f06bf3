#!/usr/bin/env bash
# CI: builds the libFuzzer harnesses of engine/scene (tests/fuzz, Debian's clang) in
# build-fuzz/ and runs each for APM_FUZZ_SECONDS (default 30) from the shipped scenes and
# tests/fuzz/corpus/. Fails on any crash, leak, hang (10 s an input) or failed check; the
# reproducer is left in build-fuzz/artifacts/ (docs/RELIABILITY.md says what to do with it),
# beside the failed run's log and the inputs it had collected: a finding that an earlier
# input caused (memory written after it was freed) needs them to be replayed.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${APM_FUZZ_SECONDS:-30}

if [ ! -f build-fuzz/CMakeCache.txt ]; then
    CC=clang CXX=clang++ cmake -S . -B build-fuzz -DAPM_BUILD_FUZZ=ON \
        -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
fi
cmake --build build-fuzz -j "$(nproc)" 2>&1 | grep -vE '^\[ *[0-9]+%\]|^-- ' || true
test "${PIPESTATUS[0]}" -eq 0

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/scene_seeds" "$work/mesh_seeds" build-fuzz/artifacts
cp scenes/*.yaml "$work/scene_seeds/"
cp scenes/meshes/* tests/data/meshes/* "$work/mesh_seeds/"

# run HARNESS [libFuzzer options and seed folders...]: the first folder collects new inputs.
run() {
    local harness=$1
    shift
    mkdir -p "$work/$harness"
    if ! LSAN_OPTIONS=suppressions=tests/fuzz/lsan.supp \
        "build-fuzz/tests/fuzz/$harness" -max_total_time="$seconds" -timeout=10 \
        -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="build-fuzz/artifacts/$harness-" "$work/$harness" "$@" \
        >"$work/$harness.log" 2>&1; then
        tail -n 40 "$work/$harness.log"
        rm -rf "build-fuzz/artifacts/$harness-corpus"
        cp -r "$work/$harness" "build-fuzz/artifacts/$harness-corpus"
        cp "$work/$harness.log" "build-fuzz/artifacts/$harness.log"
        echo "ci_fuzz: $harness failed; reproducer in build-fuzz/artifacts/, with the" \
            "run's log ($harness.log) and collected inputs ($harness-corpus/)" >&2
        exit 1
    fi
    echo "ci_fuzz: $harness: $(sed -n 's/^stat::number_of_executed_units: *//p' \
        "$work/$harness.log") inputs in ${seconds} s, no failure"
}
# Scene inputs up to 8 KiB (many_spheres.yaml is read truncated: still a useful seed).
run scene_fuzz -max_len=8192 -dict=tests/fuzz/scene.dict "$work/scene_seeds" \
    tests/fuzz/corpus/scene
run mesh_fuzz -max_len=4096 "$work/mesh_seeds" tests/fuzz/corpus/mesh
# Mitsuba XML inputs up to 8 KiB, from tests/bench/cornell.xml and the corpus.
mkdir -p "$work/xml_seeds"
cp tests/bench/cornell.xml "$work/xml_seeds/"
run xml_fuzz -max_len=8192 -dict=tests/fuzz/xml.dict "$work/xml_seeds" tests/fuzz/corpus/xml
