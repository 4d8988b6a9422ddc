#!/usr/bin/env bash
# SLURM job script: one master and N-1 workers.
#   sbatch --ntasks=6 deploy/slurm_job.sh path/to/config.yaml
# Each worker holds one cluster of the map; give every task the memory its
# cluster needs (see bench/ for memory per worker), e.g. --mem-per-cpu=4G.
#SBATCH --job-name=dpba
#SBATCH --ntasks=6
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=4G
#SBATCH --time=04:00:00
#SBATCH --output=dpba-%j.log
set -euo pipefail
config=${1:?usage: sbatch deploy/slurm_job.sh CONFIG.yaml}
root=${DPBA_ROOT:-$(cd "$(dirname "$0")/.." && pwd)}
# Open MPI's mpirun reads the SLURM allocation and starts one process per
# task; rank 0 becomes the master.
exec mpirun "$root/build/bin/dpba_master" "$config"
