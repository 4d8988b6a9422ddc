#!/usr/bin/env bash
# The paper's Table 2/3 convergence rows and a Fig. 5-style plot: the
# central pba once, then dpba for beta in {1.06, 1.1, 1.2}, nogauge, and
# L in {3, 5, 10}, all from the same map and the same pgo/augment.
# Per variant: ATE as a fraction of pgo's and of pba's, and the final global
# and local cost as fractions of pba's final cost (CSV and plot).
# Usage: bench/dpba_convergence.sh [MAP_DIR] [OUT_DIR] [OUTER_ITERATIONS]
#   MAP_DIR defaults to the `small` preset (generated when missing),
#   OUTER_ITERATIONS to Table 4's 250. DPBA_BIN_DIR overrides build/bin.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${DPBA_BIN_DIR:-$root/build/bin}
out=$(realpath -m "${2:-$root/out/bench/dpba_convergence}")
map=$(realpath -m "${1:-$out/small}")
outer=${3:-250}
source "$root/deploy/mpi_env.sh"
mkdir -p "$out"
[ -f "$map/map.yaml" ] || "$bin/dpba_synth" --preset small --seed 1 --out "$map"

# name clusters beta gauge; at most 5 workers hold the clusters (the result
# does not depend on how many workers hold them).
variants=(
  "L5 5 1.06 true"
  "L5_nogauge 5 1.06 false"
  "L3 3 1.06 true"
  "L10 10 1.06 true"
  "L5_beta1.1 5 1.1 true"
  "L5_beta1.2 5 1.2 true"
)
run() {  # name ranks config-lines...
  local name=$1 ranks=$2
  shift 2
  mkdir -p "$out/$name"
  printf 'map: %s\noutput: result\n' "$map" >"$out/$name/config.yaml"
  printf '%s\n' "$@" >>"$out/$name/config.yaml"
  local start=$SECONDS
  if ! mpirun -np "$ranks" "$bin/dpba_master" "$out/$name/config.yaml" \
      >"$out/$name/run.log" 2>&1; then
    echo "dpba_convergence: $name failed, see $out/$name/run.log" >&2
    exit 1
  fi
  echo "dpba_convergence: $name done in $((SECONDS - start)) s" >&2
}
run pba 1 "solver: pba"
for variant in "${variants[@]}"; do
  read -r name clusters beta gauge <<<"$variant"
  workers=$((clusters < 5 ? clusters : 5))
  run "$name" $((workers + 1)) "clustering:" "  num_clusters: $clusters" \
    "dpba:" "  max_outer_iterations: $outer" "  consensus:" \
    "    beta: $beta" "    gauge: $gauge"
done
specs=()
for variant in "${variants[@]}"; do
  read -r name clusters beta gauge <<<"$variant"
  specs+=("$name:$clusters:$beta:$gauge")
done
/usr/bin/python3 "$root/bench/dpba_report.py" convergence "$out" "${specs[@]}"
