#!/usr/bin/env bash
# The README demo: installs the dependencies, builds, generates the `small`
# synthetic scene and runs `mpirun -np 6 dpba_master` on it.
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
cat > "$out/config.yaml" <<CONFIG
map: map
output: result
CONFIG
mpirun -np "$ranks" --oversubscribe "$root/build/bin/dpba_master" "$out/config.yaml"
