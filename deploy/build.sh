#!/usr/bin/env bash
# Configures and builds dpba (Release) into ./build: every target, or only
# the TARGETs named (and what they need).
# Usage: deploy/build.sh [JOBS [TARGET...]]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
jobs=${1:-$(nproc)}
shift || true
targets=()
for target in "$@"; do targets+=(--target "$target"); done
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$root/build" -j "$jobs" "${targets[@]}"
