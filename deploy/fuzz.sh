#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz/ with clang, AddressSanitizer
# and UndefinedBehaviorSanitizer (-DDPBA_FUZZ=ON) into ./build-fuzz, replays
# the inputs of tests/fuzz/regressions/ (each once fixed), then fuzzes every
# harness for SECONDS from its seed corpus and prints what each executed.
# A crash, a hang over 10 s, more than 2 GB of memory or an exception the
# reader does not promise is a finding: its input is kept in
# build-fuzz/fuzz/<harness>/ and the script fails.
# Usage: deploy/fuzz.sh [SECONDS [JOBS]] (default 60 s per harness).
# Exit status: 0 nothing found, 1 a finding or a failed build, 2 bad usage.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
jobs=${2:-$(nproc)}
if ! [[ "$seconds" =~ ^[0-9]+$ && "$jobs" =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: deploy/fuzz.sh [SECONDS [JOBS]]" >&2
  exit 2
fi
"$root/deploy/install_deps.sh" --fuzz
build=$root/build-fuzz
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDPBA_FUZZ=ON
cmake --build "$build" -j "$jobs" --target fuzz_harnesses
export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
harnesses=(map_reader config messages sequence_lists)
work=$build/fuzz
status=0
summary=()
for name in "${harnesses[@]}"; do
  binary=$build/bin/${name}_fuzz
  dir=$work/$name
  rm -rf "$dir"
  mkdir -p "$dir/corpus" "$dir/findings"
  if [ "$name" = messages ]; then
    "$build/bin/messages_fuzz_seeds" "$dir/corpus"
  else
    cp "$root/tests/fuzz/corpus/$name/"* "$dir/corpus/"
  fi
  regressions=("$root/tests/fuzz/regressions/$name/"*)
  if [ -e "${regressions[0]}" ]; then
    echo "fuzz: $name: replaying ${#regressions[@]} regression inputs"
    if ! "$binary" -rss_limit_mb=2048 -timeout=10 "${regressions[@]}" \
        > "$dir/regressions.log" 2>&1; then
      echo "fuzz: $name: a regression input fails again:" >&2
      tail -30 "$dir/regressions.log" >&2
      status=1
    fi
  fi
  echo "fuzz: $name: ${seconds} s from $(ls "$dir/corpus" | wc -l) seeds"
  if "$binary" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$dir/findings/" \
      "$dir/corpus" > "$dir/fuzz.log" 2>&1; then
    outcome=none
  else
    outcome="FOUND: $(ls "$dir/findings")"
    tail -40 "$dir/fuzz.log" >&2
    status=1
  fi
  executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$dir/fuzz.log" | tail -1)
  summary+=("$(printf '%-16s %8s s %12s inputs %6s in corpus   %s' "$name" \
    "$seconds" "${executed:-?}" "$(ls "$dir/corpus" | wc -l)" "$outcome")")
done
echo "fuzz: harness, time, inputs executed, corpus, findings"
printf '  %s\n' "${summary[@]}"
exit $status
