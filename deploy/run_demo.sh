#!/usr/bin/env bash
# The README demo: installs the dependencies, builds, generates the `small`
# synthetic scene, runs `mpirun -np 6 dpba_master` on it (dpba: 5 workers,
# one cluster each) and plots the convergence and the trajectories.
# Usage: deploy/run_demo.sh [NUM_RANKS] [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
ranks=${1:-6}
out=$(realpath -m "${2:-$root/out/demo}")

"$root/deploy/install_deps.sh"
"$root/deploy/build.sh"
source "$root/deploy/mpi_env.sh"

if [ ! -f "$out/map/map.yaml" ]; then
  "$root/build/bin/dpba_synth" --preset small --seed 1 --out "$out/map"
fi
# dpba on the workers; 30 outer iterations keep the demo near a minute
# (Table 4's 250 are the default).
cat > "$out/config.yaml" <<CONFIG
map: map
output: result
dpba:
  max_outer_iterations: 30
CONFIG
mpirun -np "$ranks" --oversubscribe "$root/build/bin/dpba_master" "$out/config.yaml"
/usr/bin/python3 "$root/tools/dpba_plot.py" "$out/result"
echo "run_demo: outputs in $out/result; plots: $out/result/convergence.png, $out/result/trajectory.png"
