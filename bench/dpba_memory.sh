#!/usr/bin/env bash
# Memory per rank against the number of clusters L (the paper's Fig. 2 and
# Table 3): on each map, the central pba (L = 1, one rank) and dpba with L
# clusters on L workers, L in {3, 5, 10, 15, 30}. Peak RSS of the master and
# of every worker as each process measures it (metrics.json), checked once
# per map from outside with GNU time (the L = 5 run), residuals per worker,
# and the time per outer iteration (slowest worker's local update, CPU, plus
# the consensus) against one central LM iteration.
# All runs start from the same map, refined once by pgo and augment (and one
# pba iteration), so that they all skip those stages.
# Usage: bench/dpba_memory.sh [OUT_DIR] [NAME=MAP_DIR | PRESET]...
#   default: small euroc (generated when missing; euroc takes minutes).
#   DPBA_BIN_DIR overrides build/bin; DPBA_MEMORY_CLUSTERS the list of L;
#   DPBA_MEMORY_OUTER the outer iterations per dpba run (2), DPBA_MEMORY_PBA
#   the central run's LM iterations (3), DPBA_MEMORY_LEVELS the image
#   pyramid levels of the measured runs (pba.pyramid.levels, 1).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${DPBA_BIN_DIR:-$root/build/bin}
out=$(realpath -m "${1:-$root/out/bench/dpba_memory}")
shift || true
maps=("$@")
[ ${#maps[@]} -gt 0 ] || maps=(small euroc)
clusters=(${DPBA_MEMORY_CLUSTERS:-3 5 10 15 30})
outer=${DPBA_MEMORY_OUTER:-2}
pba_iterations=${DPBA_MEMORY_PBA:-3}
levels=${DPBA_MEMORY_LEVELS:-1}
source "$root/deploy/mpi_env.sh"
mkdir -p "$out"
[ -x /usr/bin/time ] || { echo "dpba_memory: GNU time (/usr/bin/time) is missing" >&2; exit 1; }

run() {  # run DIR RANKS WRAPPER... : dpba_master on DIR/config.yaml
  local dir=$1 ranks=$2
  shift 2
  local start=$SECONDS
  if ! mpirun -np "$ranks" "$@" "$bin/dpba_master" "$dir/config.yaml" >"$dir/run.log" 2>&1; then
    echo "dpba_memory: $dir failed, see $dir/run.log" >&2
    exit 1
  fi
  echo "dpba_memory: $dir ($ranks ranks) done in $((SECONDS - start)) s" >&2
}

names=()
for spec in "${maps[@]}"; do
  name=${spec%%=*}
  names+=("$name")
  map=$out/$name/input
  if [ "$spec" != "$name" ]; then
    map=$(realpath "${spec#*=}")
  elif [ ! -f "$map/map.yaml" ]; then
    "$bin/dpba_synth" --preset "$name" --seed 1 --out "$map"
  fi
  # pgo and augment once: every measured run reads the refined map.
  prepare=$out/$name/prepare
  mkdir -p "$prepare"
  printf 'map: %s\noutput: result\nsolver: pba\npba:\n  max_iterations: 1\n' "$map" >"$prepare/config.yaml"
  [ -f "$prepare/result/map/map.yaml" ] || run "$prepare" 1
  refined=$prepare/result/map

  central=$out/$name/L1
  mkdir -p "$central"
  printf 'map: %s\noutput: result\nsolver: pba\npba:\n  max_iterations: %s\n  pyramid:\n    levels: %s\n    coarse_max_iterations: 1\n' \
    "$refined" "$pba_iterations" "$levels" >"$central/config.yaml"
  run "$central" 1
  for L in "${clusters[@]}"; do
    dir=$out/$name/L$L
    mkdir -p "$dir"
    printf 'map: %s\noutput: result\nclustering:\n  num_clusters: %s\ndpba:\n  max_outer_iterations: %s\n  coarse_outer_iterations: 1\npba:\n  pyramid:\n    levels: %s\n' \
      "$refined" "$L" "$outer" "$levels" >"$dir/config.yaml"
    if [ "$L" = 5 ]; then
      # GNU time's maximum resident set size (KiB) of every rank.
      run "$dir" $((L + 1)) sh -c 'exec /usr/bin/time -f %M -o "$0.$OMPI_COMM_WORLD_RANK" "$@"' "$dir/gnu_time"
    else
      run "$dir" $((L + 1))
    fi
  done
done
/usr/bin/python3 "$root/bench/dpba_report.py" memory "$out" "${names[@]}"
echo "dpba_memory: $out/memory.csv, $out/memory.png" >&2
