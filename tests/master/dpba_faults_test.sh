#!/usr/bin/env bash
# What only mpirun shows of dpba's faults (docs/design.md "Faults"; the
# faults a worker reports, replies that do not fit or do not decode and a
# worker that ends are tests/master/dpba_loop_test.cc, in one process): a
# worker rank killed (SIGKILL) in the middle of the outer loop. The job must
# exit nonzero within seconds, mpirun must name the rank, no rank may be
# left running, the outputs of an earlier run must be untouched, and the
# next run must work. Usage: dpba_faults_test.sh BIN_DIR WORK_DIR
set -uo pipefail
bin=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../../deploy/mpi_env.sh"

source "$here/../support/checks.sh"
# run_master NAME [--set KEY=VALUE...]: 4 ranks on config.yaml; sets `code`
# (124: it hung).
run_master() {
  local name=$1
  shift
  timeout 120 mpirun -np 4 --oversubscribe "$bin/dpba_master" "$work/config.yaml" "$@" \
    >"$work/$name.out" 2>"$work/$name.err"
  code=$?
}
# The committed outputs: not the staging folder .running/ a killed run
# leaves (the next run replaces it).
outputs_digest() {
  (cd "$work/out" && find . -type f ! -path './.running/*' -print0 |
    sort -z | xargs -0 md5sum)
}
no_rank_left() { ! pgrep -f "$bin/dpba_master" >/dev/null; }
# The pid of the dpba_master process of MPI rank $1, "" when none.
pid_of_rank() {
  local pid
  for pid in $(pgrep -f "$bin/dpba_master"); do
    if tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$1"; then
      echo "$pid"
      return
    fi
  done
}

rm -rf "$work"
mkdir -p "$work"
"$bin/dpba_synth" --preset tiny --seed 3 --out "$work/map" >/dev/null || {
  echo "FAIL: dpba_synth could not generate the test scene" >&2
  exit 1
}
printf 'map: map\noutput: out\ndpba:\n  max_outer_iterations: 4\n' >"$work/config.yaml"
run_master good
check "a run exits 0 (got $code)" test "$code" -eq 0
before=$(outputs_digest)

# A long run (no stopping rule) whose worker rank 2 is killed once the
# master logged its second outer iteration.
timeout 120 mpirun -np 4 --oversubscribe "$bin/dpba_master" "$work/config.yaml" \
  --set dpba.max_outer_iterations=100000 --set dpba.function_tolerance=0 \
  >"$work/killed.out" 2>"$work/killed.err" &
job=$!
killed=""
for _ in $(seq 1 600); do
  if grep -q "dpba outer 2/" "$work/killed.out" "$work/killed.err" 2>/dev/null; then
    killed=$(pid_of_rank 2)
    [ -n "$killed" ] && kill -KILL "$killed"
    break
  fi
  sleep 0.1
done
kill_time=$SECONDS
wait "$job"
code=$?
seconds=$((SECONDS - kill_time))
check "the run reached its second outer iteration and rank 2 was killed" test -n "$killed"
check "killed: exits nonzero without hanging (got $code)" test "$code" -ne 0 -a "$code" -ne 124
check "killed: ends within 30 s of the kill (took $seconds s)" test "$seconds" -le 30
check "killed: mpirun names the killed rank ($(grep -i "rank" "$work/killed.err" | head -n 2 | tr '\n' ' '))" \
  contains "$work/killed.err" "rank 2"
check "killed: no rank is left running" no_rank_left
check "killed: the earlier outputs are untouched" test "$(outputs_digest)" = "$before"

# A run after the kill works and leaves no staging folder behind.
run_master good_again
check "a run after the kill exits 0 (got $code)" test "$code" -eq 0
check "a run after the kill leaves no staging folder" test ! -e "$work/out/.running"

finish_checks dpba_faults_test
