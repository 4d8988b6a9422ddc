#!/usr/bin/env bash
# The README demo: installs the dependencies, builds, generates the `small`
# synthetic scene, runs `mpirun -np 6 dpba_master` on it (dpba: 5 workers,
# one cluster each), then the central pba on the same map, prints the two
# solvers' rows side by side and plots dpba's convergence and trajectories.
# Usage: deploy/run_demo.sh [NUM_RANKS] [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
ranks=${1:-6}
out=$(realpath -m "${2:-$root/out/demo}")

"$root/deploy/install_deps.sh"
# Only what the demo runs; deploy/run_tests.sh builds the rest.
"$root/deploy/build.sh" "$(nproc)" dpba_master dpba_synth
source "$root/deploy/mpi_env.sh"

if [ ! -f "$out/map/map.yaml" ]; then
  "$root/build/bin/dpba_synth" --preset small --seed 1 --out "$out/map"
fi
# dpba on the workers at its defaults (at most 60 outer iterations,
# docs/design.md "Convergence"), then the central pba on the same map, for
# the comparison.
cat > "$out/config.yaml" <<CONFIG
map: map
output: result
CONFIG
cat > "$out/config_pba.yaml" <<CONFIG
map: map
output: result_pba
solver: pba
CONFIG
mpirun -np "$ranks" --oversubscribe "$root/build/bin/dpba_master" "$out/config.yaml"
mpirun -np 1 "$root/build/bin/dpba_master" "$out/config_pba.yaml" >"$out/pba.log" 2>&1 || {
  echo "run_demo: the central pba failed, see $out/pba.log" >&2
  exit 1
}
echo "dpba next to the central pba on the same map:"
/usr/bin/python3 "$root/tools/dpba_compare.py" "$out/result" "$out/result_pba"
/usr/bin/python3 "$root/tools/dpba_plot.py" "$out/result"
echo "run_demo: outputs in $out/result and $out/result_pba; plots: $out/result/convergence.png, $out/result/trajectory.png"
