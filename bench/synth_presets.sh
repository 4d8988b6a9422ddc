#!/usr/bin/env bash
# Generates each synthetic preset once and reports its size and generation
# time as CSV (preset,seconds,keyframes,points,observations,bytes).
# Usage: bench/synth_presets.sh [OUT_DIR] [PRESETS...]   (default: tiny small euroc)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(realpath -m "${1:-$root/out/bench/synth}")
shift || true
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(tiny small euroc)
mkdir -p "$out"
echo "preset,seconds,keyframes,points,observations,bytes" | tee "$out/synth_presets.csv"
for preset in "${presets[@]}"; do
  start=$(date +%s.%N)
  "$root/build/bin/dpba_synth" --preset "$preset" --seed 1 --out "$out/$preset" >/dev/null
  end=$(date +%s.%N)
  rows() { echo $(($(wc -l <"$out/$preset/$1") - 1)); }
  printf '%s,%.1f,%s,%s,%s,%s\n' "$preset" "$(awk "BEGIN{print $end - $start}")" \
    "$(rows frames.csv)" "$(rows points.csv)" "$(rows observations.csv)" \
    "$(du -sb "$out/$preset" | cut -f1)" | tee -a "$out/synth_presets.csv"
done
