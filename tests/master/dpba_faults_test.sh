#!/usr/bin/env bash
# What only mpirun shows of dpba's faults (docs/design.md "Faults",
# "Checkpoints"; the
# faults a worker reports, replies that do not fit or do not decode and a
# worker that ends are tests/master/dpba_loop_test.cc, in one process): a
# worker rank killed (SIGKILL) in the middle of the outer loop. The job must
# exit nonzero within seconds, mpirun must name the rank, no rank may be
# left running, the outputs of an earlier run must be untouched, and the
# next run must work. A run killed after a checkpoint and resumed ends as
# the uninterrupted run does, and so does one stopped by SIGUSR1. Usage: dpba_faults_test.sh BIN_DIR WORK_DIR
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

# kill_rank_2_after TEXT LOG: once LOG.out or LOG.err (a run's) contains
# TEXT, within 60 s, kills rank 2 with SIGKILL; sets `killed` to its pid ("":
# none was killed).
kill_rank_2_after() {
  killed=""
  for _ in $(seq 1 600); do
    if grep -q "$1" "$2.out" "$2.err" 2>/dev/null; then
      killed=$(pid_of_rank 2)
      [ -n "$killed" ] && kill -KILL "$killed"
      return
    fi
    sleep 0.1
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
kill_rank_2_after "dpba outer 2/" "$work/killed"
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

# Checkpoint and resume: a run killed (rank 2, SIGKILL) after a checkpoint
# and resumed with --resume, on 2 workers instead of 3, ends with the poses
# and points of the uninterrupted run, bit for bit.
resume_config() { # NAME: 3 clusters, 60 outer iterations, a checkpoint every 5
  printf 'map: map\noutput: %s\nclustering:\n  num_clusters: 3\ndpba:\n  max_outer_iterations: 60\n  function_tolerance: 0\n  checkpoint_every: 5\n' \
    "$1" >"$work/$1.yaml"
}
resume_config whole
resume_config resumed
timeout 120 mpirun -np 4 --oversubscribe "$bin/dpba_master" "$work/whole.yaml" \
  >"$work/whole.out" 2>"$work/whole.err"
check "resume: the uninterrupted run exits 0 (got $?)" test "$?" -eq 0
timeout 120 mpirun -np 4 --oversubscribe "$bin/dpba_master" "$work/resumed.yaml" \
  >"$work/interrupted.out" 2>"$work/interrupted.err" &
job=$!
kill_rank_2_after "checkpoint after outer iteration 10" "$work/interrupted"
wait "$job"
code=$?
check "resume: rank 2 was killed after the checkpoint of outer iteration 10" test -n "$killed"
check "resume: the killed run exits nonzero (got $code)" test "$code" -ne 0 -a "$code" -ne 124
check "resume: the killed run left its checkpoint" test -s "$work/resumed/.running/dpba_checkpoint.bin"
timeout 120 mpirun -np 3 --oversubscribe "$bin/dpba_master" "$work/resumed.yaml" --resume \
  >"$work/resume.out" 2>"$work/resume.err"
code=$?
check "resume: --resume exits 0 (got $code; $(tail -n 1 "$work/resume.err"))" test "$code" -eq 0
check "resume: it continued from a checkpoint" \
  contains "$work/resume.err" "dpba: resumed at outer iteration 11"
for file in map/frames.csv map/points.csv trajectory_dpba.tum; do
  check "resume: $file equals the uninterrupted run's" cmp -s "$work/whole/$file" "$work/resumed/$file"
done
check "resume: the finished run keeps no checkpoint" test ! -e "$work/resumed/dpba_checkpoint.bin"
timeout 60 mpirun -np 3 --oversubscribe "$bin/dpba_master" "$work/resumed.yaml" --resume \
  >"$work/no_checkpoint.out" 2>"$work/no_checkpoint.err"
code=$?
check "resume: --resume without a checkpoint exits 1 (got $code)" test "$code" -eq 1
check "resume: ... naming the checkpoint it looked for" \
  contains "$work/no_checkpoint.err" "--resume: no checkpoint $work/resumed/.running/dpba_checkpoint.bin"
check "resume: no rank is left running" no_rank_left

# SIGUSR1 to mpirun (a scheduler's warning before its time limit): the
# master checkpoints after its current outer iteration and stops with exit
# code 3; --resume then ends as the uninterrupted run.
resume_config signalled
timeout 120 mpirun -np 4 --oversubscribe "$bin/dpba_master" "$work/signalled.yaml" \
  >"$work/signalled.out" 2>"$work/signalled.err" &
job=$!
for _ in $(seq 1 600); do
  grep -q "dpba outer 7/" "$work/signalled.out" "$work/signalled.err" 2>/dev/null && break
  sleep 0.1
done
pkill -USR1 -P "$job"  # mpirun, the child of timeout
wait "$job"
code=$?
check "signal: the signalled run exits 3 (got $code)" test "$code" -eq 3
check "signal: ... saying where it stopped" \
  contains "$work/signalled.err" "dpba_master: stopped after the checkpoint of outer iteration"
check "signal: its checkpoint is there" test -s "$work/signalled/.running/dpba_checkpoint.bin"
timeout 120 mpirun -np 4 --oversubscribe "$bin/dpba_master" "$work/signalled.yaml" --resume \
  >"$work/signalled_resume.out" 2>"$work/signalled_resume.err"
code=$?
check "signal: --resume exits 0 (got $code)" test "$code" -eq 0
for file in map/frames.csv map/points.csv trajectory_dpba.tum; do
  check "signal: $file equals the uninterrupted run's" cmp -s "$work/whole/$file" "$work/signalled/$file"
done

# A run after the kill works and leaves no staging folder behind.
run_master good_again
check "a run after the kill exits 0 (got $code)" test "$code" -eq 0
check "a run after the kill leaves no staging folder" test ! -e "$work/out/.running"

finish_checks dpba_faults_test
