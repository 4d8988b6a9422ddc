#!/usr/bin/env bash
# dpba against the central pba on one map (docs/accuracy.md "dpba against
# pba"): pba once, then dpba at its defaults and with one change each, all
# from the same map and the same pgo/augment:
#   default        the defaults (multipliers, refit, one successful local
#                  step, the stopping rule; docs/design.md "Convergence")
#   paper          Table 4 and suppl. B: no multipliers, no refit, two
#                  successful local steps, no stopping rule
#   no_multipliers, no_refit, two_steps, nogauge, beta1.1: the defaults
#                  with that one change
#   L3, L10        the defaults at another number of clusters
# Per variant (CSV and a plot of global cost and ATE per outer iteration
# and per second of time to solution, the slowest worker's local updates
# plus the consensus): ATE and final global cost as fractions of pba's,
# and the time to solution over pba's CPU time to its end and to the cost
# dpba ended at.
# Usage: bench/dpba_convergence.sh [MAP_DIR] [OUT_DIR] [OUTER_ITERATIONS]
#   MAP_DIR defaults to the `small` preset (generated when missing),
#   OUTER_ITERATIONS (dpba.max_outer_iterations) to the default 60. The
#   clusters (L = 5 unless the variant says) go to at most 5 workers.
#   DPBA_BIN_DIR overrides build/bin.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${DPBA_BIN_DIR:-$root/build/bin}
out=$(realpath -m "${2:-$root/out/bench/dpba_convergence}")
map=$(realpath -m "${1:-$out/small}")
outer=${3:-60}
source "$root/deploy/mpi_env.sh"
mkdir -p "$out"
[ -f "$map/map.yaml" ] || "$bin/dpba_synth" --preset small --seed 1 --out "$map"

# name clusters dpba-settings...
variants=(
  "default 5"
  "paper 5 consensus.multipliers=false local.refit_iterations=0 local.max_successful_iterations=2 function_tolerance=0"
  "no_multipliers 5 consensus.multipliers=false"
  "no_refit 5 local.refit_iterations=0"
  "two_steps 5 local.max_successful_iterations=2"
  "nogauge 5 consensus.gauge=false"
  "beta1.1 5 consensus.beta=1.1"
  "L3 3"
  "L10 10"
)
run() {  # name ranks [--set key=value ...]
  local name=$1 ranks=$2
  shift 2
  mkdir -p "$out/$name"
  printf 'map: %s\noutput: result\n' "$map" >"$out/$name/config.yaml"
  local start=$SECONDS
  if ! mpirun -np "$ranks" --oversubscribe "$bin/dpba_master" \
      "$out/$name/config.yaml" "$@" >"$out/$name/run.log" 2>&1; then
    echo "dpba_convergence: $name failed, see $out/$name/run.log" >&2
    exit 1
  fi
  echo "dpba_convergence: $name done in $((SECONDS - start)) s" >&2
}
run pba 1 --set solver=pba
specs=()
for variant in "${variants[@]}"; do
  read -r name clusters settings <<<"$variant"
  workers=$((clusters < 5 ? clusters : 5))
  sets=(--set "clustering.num_clusters=$clusters" --set "dpba.max_outer_iterations=$outer")
  for setting in $settings; do sets+=(--set "dpba.$setting"); done
  run "$name" $((workers + 1)) "${sets[@]}"
  specs+=("$name:$clusters:${settings// /,}")
done
/usr/bin/python3 "$root/bench/dpba_report.py" convergence "$out" "${specs[@]}"
