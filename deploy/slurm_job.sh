#!/usr/bin/env bash
# SLURM batch script for dpba: one MPI rank per task, rank 0 is the master,
# ranks 1..N-1 the workers (one cluster of the map each).
#
#   sbatch deploy/slurm_job.sh config.yaml                  # 6 ranks, below
#   sbatch --ntasks=11 --mem-per-cpu=8G deploy/slurm_job.sh config.yaml \
#     --set pba.max_iterations=20     # arguments after the config: dpba_master's
#
# Options given to sbatch on the command line override the #SBATCH lines.
#
# Ranks: --ntasks = 1 master + one worker per cluster (clustering.num_clusters
#   0 means one cluster per worker). --cpus-per-task = pba.num_threads.
# Memory: --mem-per-cpu is memory per allocated CPU: with --cpus-per-task=1
#   it is one rank's memory; with T CPUs per task give (rank memory) / T.
#   Every rank gets the same, so size it for the largest rank:
#   - measured: a run's <output>/metrics.json lists each rank's peak RSS
#     ("ranks"); a run on the same map with the same ranks needs the same;
#   - estimated: dpba_bench_pba's memory.peak_rss_per_observation (images
#     included) times the observations a rank solves. Until the distributed
#     solver is in, rank 0 solves the whole map (all its observations); a
#     worker then solves one cluster: the map's observations times the largest
#     obs_fraction of dpba_bench_clusters at clusters = workers.
#   Add a quarter for headroom. Where SLURM enforces memory, a rank that
#   exceeds it is killed and the job fails.
# Outputs: dpba writes its results to the config's `output:` folder (relative
#   to the config file); this job's log, stdout and stderr of every rank, goes
#   to dpba-<job id>.log in the directory sbatch was run from (or --chdir).
# Build: the binaries are taken from $DPBA_ROOT/build/bin; without DPBA_ROOT,
#   from the directory sbatch was run from ($SLURM_SUBMIT_DIR: submit from
#   the repository's root), else from this script's repository when it is run
#   directly. sbatch runs a copy of this script from its spool directory, so
#   the script's own location says nothing there.
# Launcher: Open MPI's mpirun, which takes the allocation from SLURM and
#   starts its daemons on the other nodes through srun; it needs nothing of
#   SLURM's MPI plugins. DPBA_LAUNCHER=srun starts the ranks with
#   `srun --mpi=pmix` instead, where SLURM has PMIx (Debian's slurm-wlm and
#   openmpi-bin do; plain `srun` without --mpi=pmix does not start them).
# Time limit and preemption: dpba writes a checkpoint every
#   dpba.checkpoint_every outer iterations. Five minutes before the time
#   limit SLURM signals this script (--signal=B:USR1@300); it passes USR1 to
#   the ranks, dpba_master checkpoints after its current outer iteration and
#   stops (exit 3), and the script requeues the job (scontrol requeue). A
#   requeued job (--requeue; also after a preemption or a node failure,
#   SLURM_RESTART_COUNT > 0) runs dpba_master with --resume when its
#   checkpoint is there, and continues from it. `--signal`'s lead time must
#   cover one outer iteration and the checkpoint.
# Exit code: dpba_master's (0 success, 1 bad input or failed run, 2 usage);
#   this script's own errors exit 1 (missing config or build) or 2 (usage);
#   0 after it requeued the job.
#
#SBATCH --job-name=dpba
#SBATCH --ntasks=6
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=4G
#SBATCH --time=04:00:00
#SBATCH --output=dpba-%j.log
#SBATCH --open-mode=append
#SBATCH --requeue
#SBATCH --signal=B:USR1@300
set -euo pipefail

die() {
  echo "slurm_job: $2" >&2
  exit "$1"
}

[ $# -ge 1 ] || die 2 "usage: sbatch [SBATCH OPTIONS] deploy/slurm_job.sh CONFIG.yaml [DPBA_MASTER OPTIONS]"
config=$1
shift
[ -f "$config" ] || die 1 "config not found: $config (relative to $PWD)"

if [ -n "${DPBA_ROOT:-}" ]; then
  candidates=("$DPBA_ROOT")
else
  candidates=(${SLURM_SUBMIT_DIR:+"$SLURM_SUBMIT_DIR"} "$(cd "$(dirname "$0")/.." && pwd)")
fi
root=""
for candidate in "${candidates[@]}"; do
  if [ -x "$candidate/build/bin/dpba_master" ]; then
    root=$candidate
    break
  fi
done
[ -n "$root" ] || die 1 "no build/bin/dpba_master in ${candidates[*]}: submit from the repository's root or set DPBA_ROOT"
master=$root/build/bin/dpba_master

# Open MPI refuses root without these; ordinary users do not need them.
if [ "$(id -u)" -eq 0 ]; then
  # shellcheck source=deploy/mpi_env.sh
  source "$root/deploy/mpi_env.sh"
fi

ntasks=${SLURM_NTASKS:-1}
case ${DPBA_LAUNCHER:-mpirun} in
  # No binding: SLURM's task plugin (cgroup, affinity), where the cluster
  # has one, keeps the job on its CPUs, and a rank with pba.num_threads > 1
  # must not be bound to one core.
  mpirun) launch=(mpirun -np "$ntasks" --bind-to none) ;;
  srun) launch=(srun --mpi=pmix) ;;
  *) die 2 "DPBA_LAUNCHER must be mpirun or srun, not ${DPBA_LAUNCHER}" ;;
esac
args=("$@")
restarts=${SLURM_RESTART_COUNT:-0}
if [ "$restarts" -gt 0 ]; then
  # The checkpoint's path: the config's output folder, as dpba_master
  # resolves it (relative to the config file).
  output=$("$master" "$config" "$@" --print-config | sed -n 's/^output: *//p' | sed 's/ *#.*//' | head -n 1)
  case $output in /*) ;; *) output=$(dirname "$config")/$output ;; esac
  if [ -f "$output/.running/dpba_checkpoint.bin" ]; then
    args+=(--resume)
  else
    echo "slurm_job: restart $restarts without a checkpoint in $output/.running: starting over"
  fi
fi
echo "slurm_job: job ${SLURM_JOB_ID:-none} on ${SLURM_JOB_NODELIST:-$(hostname -s)}," \
  "$ntasks ranks, ${SLURM_CPUS_PER_TASK:-1} CPU(s) per rank, restart $restarts; $master $config ${args[*]}"

# USR1 (SLURM's warning before the time limit) goes to the launcher, which
# passes it to the ranks.
launcher=""
forward_usr1() {
  echo "slurm_job: USR1: dpba checkpoints and stops"
  [ -n "$launcher" ] && kill -USR1 "$launcher" 2>/dev/null || true
}
trap forward_usr1 USR1
"${launch[@]}" "$master" "$config" "${args[@]}" &
launcher=$!
status=0
# A trapped signal interrupts `wait`; wait again until the launcher is gone.
while true; do
  wait "$launcher" && status=0 || status=$?
  kill -0 "$launcher" 2>/dev/null || break
done
echo "slurm_job: dpba_master exited with $status"
if [ "$status" -eq 3 ] && [ -n "${SLURM_JOB_ID:-}" ]; then
  echo "slurm_job: requeueing job $SLURM_JOB_ID to resume from the checkpoint"
  scontrol requeue "$SLURM_JOB_ID"
  exit 0
fi
exit "$status"
