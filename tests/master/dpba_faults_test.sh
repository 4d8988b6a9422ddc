#!/usr/bin/env bash
# Faults in dpba (docs/design.md "Faults"): a worker made to fail while
# building its local problem, in a local update, by a reply without one of
# its clusters, or by dying, and a bad fault specification. Each run must
# exit nonzero within seconds, the master must name the worker and its
# error where the worker could report it, no rank may be left running, and
# the outputs of an earlier run must be untouched. Usage: dpba_faults_test.sh BIN_DIR WORK_DIR
set -uo pipefail
bin=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../../deploy/mpi_env.sh"

source "$here/../support/checks.sh"
# run_master NAME FAULT: 4 ranks on config.yaml with DPBA_INJECT_FAULT=FAULT;
# sets `code` (124: it hung) and `seconds`.
run_master() {
  local name=$1 fault=$2 start=$SECONDS
  DPBA_INJECT_FAULT=$fault timeout 60 mpirun -np 4 --oversubscribe \
    "$bin/dpba_master" "$work/config.yaml" >"$work/$name.out" 2>"$work/$name.err"
  code=$?
  seconds=$((SECONDS - start))
}
# The committed outputs: not failed_run/, nor the staging folder .running/ a
# killed run leaves (the next run replaces it).
outputs_digest() {
  (cd "$work/out" && find . -type f ! -path './failed_run/*' ! -path './.running/*' -print0 |
    sort -z | xargs -0 md5sum)
}
no_rank_left() { ! pgrep -f "$bin/dpba_master" >/dev/null; }

rm -rf "$work"
mkdir -p "$work"
"$bin/dpba_synth" --preset tiny --seed 3 --out "$work/map" >/dev/null || {
  echo "FAIL: dpba_synth could not generate the test scene" >&2
  exit 1
}
printf 'map: map\noutput: out\ndpba:\n  max_outer_iterations: 4\n' >"$work/config.yaml"
run_master good ""
check "a run without a fault exits 0 (got $code)" test "$code" -eq 0
before=$(outputs_digest)

# name, fault, what the master must report ("" where the worker cannot).
cases=(
  "iterate|iterate:2:3|worker 2: injected fault in outer iteration 3"
  "setup|setup:1|worker 1: building the local problem: std::bad_alloc"
  "reply|reply:1:2|worker 1: cluster 0 is missing from the reply"
  "exit|exit:3:2|"
  "bad_spec|bogus:1|worker 1: DPBA_INJECT_FAULT: unknown kind 'bogus'"
)
for entry in "${cases[@]}"; do
  IFS='|' read -r name fault message <<<"$entry"
  run_master "$name" "$fault"
  check "$name: exits nonzero without hanging (got $code after $seconds s)" \
    test "$code" -ne 0 -a "$code" -ne 124
  check "$name: ends within 30 s (took $seconds s)" test "$seconds" -le 30
  if [ -n "$message" ]; then
    check "$name: the master reports '$message' ($(tail -n 2 "$work/$name.err" | tr '\n' ' '))" \
      contains "$work/$name.err" "dpba_master: error: dpba failed: $message"
    check "$name: the failed run's outputs are kept aside" test -d "$work/out/failed_run"
  fi
  check "$name: no rank is left running" no_rank_left
  check "$name: the earlier outputs are untouched" test "$(outputs_digest)" = "$before"
done

# A run after the faults works and leaves no staging folder behind.
run_master good_again ""
check "a run after the faults exits 0 (got $code)" test "$code" -eq 0
check "a run after the faults leaves no staging folder" test ! -e "$work/out/.running"

finish_checks dpba_faults_test
