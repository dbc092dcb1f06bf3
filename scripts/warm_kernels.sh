#!/usr/bin/env bash
# Fills the kernel caches (docs/PERFORMANCE.md, "Kernel caches"): apm-engine's program
# binaries and PoCL's machine code, which PoCL generates at each kernel's first launch
# for every (local size, grid class) it meets. One small and one full-size render per
# mode meet them all, so that the first real render compiles nothing.
# usage: scripts/warm_kernels.sh [build/engine/apm-engine]
set -euo pipefail
cd "$(dirname "$0")/.."
engine=${1:-build/engine/apm-engine}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
scene=scenes/cornell.yaml
small=(--set image.width=40 --set image.height=60)
# Each mode's own budget, small (a budget that another mode ignores would warn).
declare -A quick=(
    [adaptive]="--set adaptive.caustic=2000 --set adaptive.global=20000"
    [conventional]="--set photons.caustic=2000 --set photons.global=20000"
    [reference]="--set sampling.spp=1"
)
for mode in adaptive conventional reference; do
    # shellcheck disable=SC2086 # the budget is several words
    for size in small full; do
        args=(${quick[$mode]} --set sampling.light_samples=4)
        [ "$size" = small ] && args+=("${small[@]}")
        "$engine" render "$scene" --mode "$mode" "${args[@]}" --no-stats --quiet \
            -o "$out/$size.exr"
    done
done
# The default render itself (its photon batches are the largest).
"$engine" render "$scene" --no-stats --quiet -o "$out/default.exr"
