#!/usr/bin/env bash
# Runs deploy/slurm_job.sh under a real SLURM on this host: a throwaway
# single-node cluster (munged, slurmctld, slurmd) configured in a temporary
# directory; the `tiny` synthetic scene on 3 ranks, then a job with a missing
# config and one with a dpba_master usage error, then a long job signalled
# as before its time limit (it checkpoints and requeues itself) and one
# cancelled and resubmitted with --resume, against the same run
# uninterrupted. Checks the jobs' exit codes and states, the outputs and the
# job's log; stops the daemons and removes the directory at exit, whatever
# happens.
# Installs slurm-wlm and munge (Debian) only when they are missing.
# Usage (as root, after the build): bench/slurm_check.sh
# Exits 0 only when every check passed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
start_time=$SECONDS
ranks=3
# Open MPI refuses root without these (the uninterrupted run below).
source "$root/deploy/mpi_env.sh"

say() { echo "slurm_check: $*"; }
die() {
  echo "slurm_check: FAILED: $*" >&2
  exit 1
}

[ "$(id -u)" -eq 0 ] || die "run as root (it starts munged, slurmctld and slurmd)"
for tool in dpba_master dpba_synth; do
  [ -x "$root/build/bin/$tool" ] || die "build $root/build/bin/$tool first"
done

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
  ! command -v munged >/dev/null; then
  say "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  timeout 600 apt-get update -q
  timeout 900 apt-get install -y -q slurm-wlm munge
fi

work=$(mktemp -d /tmp/dpba-slurm-check.XXXXXX)
# munged wants every directory above its socket to be searchable by all.
chmod 755 "$work"
mkdir -m 755 "$work/munge" "$work/state" "$work/spool" "$work/run"
export SLURM_CONF=$work/slurm.conf
sbatch_pid=""

stop_pid_file() { # PID_FILE NAME: TERM, up to 10 s, then KILL
  local pid
  [ -f "$1" ] || return 0
  pid=$(cat "$1")
  kill -0 "$pid" 2>/dev/null || return 0
  kill "$pid" 2>/dev/null || true
  for _ in $(seq 50); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.2
  done
  echo "slurm_check: $2 ($pid) ignored TERM; killing it" >&2
  kill -9 "$pid" 2>/dev/null || true
}

cleanup() {
  local status=$?
  set +e
  if [ "$status" -ne 0 ]; then
    for log in "$work"/slurmctld.log "$work"/slurmd.log "$work"/run/dpba-*.log; do
      [ -f "$log" ] && { echo "--- last lines of $log" >&2; tail -n 15 "$log" >&2; }
    done
  fi
  if [ -f "$work/slurmctld.pid" ]; then # every job here is this script's
    mapfile -t jobs_left < <(timeout 5 squeue -h -o %i 2>/dev/null)
    [ ${#jobs_left[@]} -eq 0 ] || timeout 10 scancel "${jobs_left[@]}" 2>/dev/null
    for _ in $(seq 25); do # the steps end before slurmd goes
      [ -z "$(timeout 5 squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.2
    done
  fi
  [ -z "$sbatch_pid" ] || kill "$sbatch_pid" 2>/dev/null
  stop_pid_file "$work/slurmd.pid" slurmd
  stop_pid_file "$work/slurmctld.pid" slurmctld
  stop_pid_file "$work/munge/munged.pid" munged
  rm -rf "$work"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

wait_for() { # SECONDS WHAT COMMAND...: polls COMMAND until it succeeds
  local limit=$1 what=$2
  shift 2
  for _ in $(seq $((limit * 5))); do
    "$@" >/dev/null 2>&1 && return 0
    sleep 0.2
  done
  die "$what not ready after ${limit} s"
}

# munge: a key and a socket of its own, beside no system munged.
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
socket=$work/munge/munge.socket
munged --key-file="$work/munge/munge.key" --socket="$socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
  --seed-file="$work/munge/munged.seed" ||
  die "munged did not start: $(tail -n 1 "$work/munge/munged.log" 2>/dev/null)"
munge_roundtrip() { munge -S "$socket" -n </dev/null | unmunge -S "$socket"; }
wait_for 10 munged munge_roundtrip

host=$(hostname -s)
cpus=$(nproc)
total_mb=$(free -m | awk '/^Mem:/ {print $2}')
margin_mb=$((total_mb / 10 > 512 ? total_mb / 10 : 512))
memory_mb=$((total_mb - margin_mb))
cat >"$SLURM_CONF" <<CONF
ClusterName=dpbacheck
SlurmctldHost=$host
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MailProg=/bin/true
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory_mb State=UNKNOWN
PartitionName=check Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -f "$SLURM_CONF" || die "slurmctld did not start"
wait_for 30 slurmctld timeout 5 scontrol ping
slurmd -f "$SLURM_CONF" || die "slurmd did not start"
node_idle() { [ "$(timeout 5 sinfo -h -n "$host" -o %t)" = idle ]; }
wait_for 60 "node $host (idle in sinfo)" node_idle
say "slurm $(slurmctld -V | awk '{print $2}') up in $((SECONDS - start_time)) s: node $host, $cpus CPUs, ${memory_mb} MB"

synth_start=$SECONDS
timeout 300 "$root/build/bin/dpba_synth" --preset tiny --seed 1 --out "$work/run/map" \
  >"$work/run/synth.log" 2>&1 || die "dpba_synth: $(tail -n 3 "$work/run/synth.log")"
printf 'map: map\noutput: result\n' >"$work/run/config.yaml"
say "tiny scene generated in $((SECONDS - synth_start)) s"

# More ranks than CPUs needs --overcommit (one CPU for the job, $ranks
# tasks on it); --oversubscribe only shares CPUs with other jobs.
overcommit=()
[ "$cpus" -ge "$ranks" ] || overcommit=(--overcommit)

# sbatch from the repository's root without DPBA_ROOT: the job script finds
# the build through SLURM_SUBMIT_DIR; --chdir puts the job (and its log) in
# the run directory. Sets job (its id) and status (sbatch --wait's exit code,
# the job's).
submit() { # CONFIG [DPBA_MASTER OPTIONS]
  # In the background, so that a signal to this script is handled at once.
  (cd "$root" && exec env -u DPBA_ROOT timeout 300 sbatch --wait --parsable \
    --nodes=1 --ntasks="$ranks" "${overcommit[@]}" --mem-per-cpu=1G --time=10 \
    --chdir="$work/run" deploy/slurm_job.sh "$@") >"$work/sbatch.out" &
  sbatch_pid=$!
  status=0
  wait "$sbatch_pid" || status=$?
  sbatch_pid=""
  job=$(cut -d';' -f1 "$work/sbatch.out")
  [ "$status" -ne 124 ] || die "sbatch --wait timed out after 300 s"
  [ -n "$job" ] || die "sbatch submitted no job (exit code $status)"
}
job_field() { # JOB FIELD: from scontrol, which keeps a finished job for MinJobAge
  timeout 10 scontrol show job "$1" | tr ' ' '\n' | sed -n "s/^$2=//p" | head -n 1
}

job_start=$SECONDS
submit "$work/run/config.yaml"
job_seconds=$((SECONDS - job_start))
log=$work/run/dpba-$job.log
state=$(job_field "$job" JobState)
exit_code=$(job_field "$job" ExitCode)
[ "$status" -eq 0 ] || die "job $job: sbatch --wait exited with $status (state $state, exit code $exit_code)"
[ "$state" = COMPLETED ] || die "job $job: state $state, not COMPLETED"
[ "$exit_code" = 0:0 ] || die "job $job: exit code $exit_code, not 0:0"
[ -f "$log" ] || die "job $job: no log $log"
grep -q "slurm_job: dpba_master exited with 0" "$log" || die "job $job: $log lacks the exit line"
# With workers the solver is dpba: its row in the table, its trajectory.
if ! grep -q "^dpba result for $work/run/map" "$log" || ! grep -qE '^ +dpba +[0-9]' "$log"; then
  die "job $job: $log lacks the result table (its dpba row)"
fi
result=$work/run/result
[ -s "$result/trajectory_dpba.tum" ] || die "no $result/trajectory_dpba.tum"
[ -f "$result/metrics.json" ] || die "no $result/metrics.json"
metrics_ranks=$(python3 -c 'import json, sys; print(len(json.load(open(sys.argv[1]))["ranks"]))' \
  "$result/metrics.json") || die "$result/metrics.json unreadable"
[ "$metrics_ranks" -eq "$ranks" ] || die "metrics.json lists $metrics_ranks ranks, not $ranks"
say "job $job: $state, exit code $exit_code, $job_seconds s; $metrics_ranks ranks in metrics.json," \
  "trajectory_dpba.tum $(wc -l <"$result/trajectory_dpba.tum") poses, log dpba-$job.log $(wc -l <"$log") lines"

submit "$work/run/missing.yaml"
bad_job=$job bad_status=$status
bad_state=$(job_field "$bad_job" JobState)
bad_exit=$(job_field "$bad_job" ExitCode)
[ "$bad_status" -eq 1 ] || die "missing config: job $bad_job: sbatch --wait exited with $bad_status, not 1"
[ "$bad_state" = FAILED ] || die "missing config: job $bad_job: state $bad_state, not FAILED"
grep -q "config not found: $work/run/missing.yaml" "$work/run/dpba-$bad_job.log" ||
  die "missing config: job $bad_job: no 'config not found' in its log"
say "job $bad_job (missing config): $bad_state, exit code $bad_exit, 'config not found' in its log"

# dpba_master's own exit code, 2 for a usage error, is the job's.
submit "$work/run/config.yaml" --no-such-option
usage_job=$job usage_status=$status
usage_exit=$(job_field "$usage_job" ExitCode)
if [ "$usage_status" -ne 2 ] || [ "$usage_exit" != 2:0 ]; then
  die "unknown option: job $usage_job: sbatch --wait exited with $usage_status, exit code $usage_exit, not 2 and 2:0"
fi
grep -q "slurm_job: dpba_master exited with 2" "$work/run/dpba-$usage_job.log" ||
  die "unknown option: job $usage_job: its log lacks dpba_master's exit code"
say "job $usage_job (dpba_master --no-such-option): $(job_field "$usage_job" JobState), exit code $usage_exit"

# Checkpoint, requeue and resume (docs/design.md "Checkpoints"): the same
# long run three times, differing only in its output folder: uninterrupted
# (mpirun, outside SLURM), signalled with USR1 (what --signal=B:USR1@300
# sends before the time limit: the job checkpoints, stops and requeues
# itself, and the requeued job resumes), and cancelled after a checkpoint
# and submitted again with --resume. Both must end with the uninterrupted
# run's poses and points, byte for byte.
long_run() { # NAME: the config run/NAME.yaml, output run/NAME
  printf 'map: map\noutput: %s\nclustering:\n  num_clusters: 3\ndpba:\n  max_outer_iterations: 150\n  function_tolerance: 0\n  checkpoint_every: 5\n' \
    "$1" >"$work/run/$1.yaml"
}
for name in whole requeued cancelled; do long_run "$name"; done
(cd "$work/run" && timeout 300 mpirun -np "$ranks" --oversubscribe "$root/build/bin/dpba_master" whole.yaml \
  >whole.log 2>&1) || die "the uninterrupted run failed: $(tail -n 3 "$work/run/whole.log")"
submit_job() { # CONFIG [DPBA_MASTER OPTIONS]: sets job, without waiting
  job=$(cd "$root" && env -u DPBA_ROOT sbatch --parsable --nodes=1 --ntasks="$ranks" \
    "${overcommit[@]}" --mem-per-cpu=1G --time=10 --chdir="$work/run" deploy/slurm_job.sh "$@" | cut -d';' -f1)
  [ -n "$job" ] || die "sbatch submitted no job"
}
wait_for_log() { # JOB TEXT: up to 120 s
  local _
  for _ in $(seq 1 1200); do
    grep -q "$2" "$work/run/dpba-$1.log" 2>/dev/null && return 0
    sleep 0.1
  done
  die "job $1: no '$2' in its log within 120 s"
}
wait_for_state() { # JOB STATE: up to 300 s
  local _ state=""
  for _ in $(seq 1 600); do
    state=$(job_field "$1" JobState)
    [ "$state" = "$2" ] && return 0
    sleep 0.5
  done
  die "job $1: state $state after 300 s, not $2"
}
same_result() { # NAME: its outputs equal the uninterrupted run's
  local file
  for file in map/frames.csv map/points.csv trajectory_dpba.tum; do
    cmp -s "$work/run/whole/$file" "$work/run/$1/$file" ||
      die "$1: $file differs from the uninterrupted run's"
  done
}

submit_job "$work/run/requeued.yaml"
wait_for_log "$job" "checkpoint after outer iteration 10"
scancel --signal=USR1 --batch "$job"
wait_for_log "$job" "requeueing job $job"
wait_for_state "$job" COMPLETED
grep -q "restart 1;.*--resume" "$work/run/dpba-$job.log" ||
  die "job $job: the requeued run did not resume: $(grep '^slurm_job:' "$work/run/dpba-$job.log" | tr '\n' ' ')"
grep -q "slurm_job: dpba_master exited with 0" "$work/run/dpba-$job.log" || die "job $job: the resumed run did not exit 0"
same_result requeued
say "job $job (USR1): checkpointed, stopped with 3, requeued, resumed at outer iteration" \
  "$(sed -n 's/.*dpba: resumed at outer iteration \([0-9]*\).*/\1/p' "$work/run/dpba-$job.log" | head -n 1)," \
  "COMPLETED with the uninterrupted run's result"

submit_job "$work/run/cancelled.yaml"
wait_for_log "$job" "checkpoint after outer iteration 10"
scancel "$job"
wait_for_state "$job" CANCELLED
cancelled_job=$job
[ -f "$work/run/cancelled/.running/dpba_checkpoint.bin" ] || die "job $job: no checkpoint after scancel"
submit "$work/run/cancelled.yaml" --resume
[ "$status" -eq 0 ] || die "job $job (--resume): sbatch --wait exited with $status"
same_result cancelled
say "job $cancelled_job cancelled after a checkpoint, job $job resubmitted with --resume:" \
  "$(job_field "$job" JobState) with the uninterrupted run's result"

say "passed in $((SECONDS - start_time)) s"
