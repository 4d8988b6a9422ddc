#!/usr/bin/env bash
# Runs dpba_bench_pba RUNS times on one map, one run after the other, and
# prints the minimum, median and maximum of each per-iteration figure: on a
# shared machine a single run of the same binary varies by tens of percent.
# Generates the map of the euroc preset (seed 1) when MAP_DIR has none.
# Usage: bench/pba_repeat.sh [RUNS] [MAP_DIR] [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
runs=${1:-5}
map=$(realpath -m "${2:-$root/out/euroc}")
out=$(realpath -m "${3:-$root/out/bench/pba_repeat}")
mkdir -p "$out"
[ -f "$map/map.yaml" ] || "$root/build/bin/dpba_synth" --preset euroc --seed 1 --out "$map"
for run in $(seq 1 "$runs"); do
  "$root/build/bin/dpba_bench_pba" --map "$map" --iterations 5 \
    --autodiff_observations 200000 >"$out/run_$run.json" 2>"$out/run_$run.log"
done
python3 - "$out" "$runs" <<'PY'
import json, statistics, sys
out, runs = sys.argv[1], int(sys.argv[2])
results = [json.load(open(f"{out}/run_{r}.json")) for r in range(1, runs + 1)]
print(f"map: {results[0]['source']}, {results[0]['observations']} observations, {runs} runs")
print("figure,min,median,max")
def row(name, values):
    print(f"{name},{min(values):.3f},{statistics.median(values):.3f},{max(values):.3f}")
for key in ("us_per_observation_iteration", "cpu_us_per_observation_iteration",
            "linearize_us", "schur_us", "factorization_us",
            "back_substitution_us", "step_evaluation_us", "structure_seconds"):
    row("native." + key, [r["native"][key] for r in results])
row("native_threads.us_per_observation_iteration",
    [r["native_threads"]["us_per_observation_iteration"] for r in results])
for key in ("native_over_ceres", "native_over_reference",
            "native_structure_over_iteration", "native_threads_speedup",
            "native_factorization_eigen_over_suite_sparse"):
    row(key, [r[key] for r in results])
for key in ("us_per_observation_iteration", "cpu_us_per_observation_iteration",
            "evaluation_us", "linear_solver_us", "residual_evaluation_us",
            "jacobian_evaluation_us", "initial_evaluation_us", "preprocess_seconds"):
    row(key, [r["analytic"][key] for r in results])
for key in ("us_per_observation_iteration", "evaluation_us", "linear_solver_us"):
    row("ceres_reference." + key, [r["ceres_reference"][key] for r in results])
row("analytic_over_reference", [r["analytic_over_reference"] for r in results])
for key in ("us_per_observation_iteration", "rest_of_iteration_us"):
    row("cost_function_alone." + key, [r["cost_function_alone"][key] for r in results])
row("autodiff_over_analytic", [r["autodiff_over_analytic"] for r in results])
row("peak_rss_per_observation", [r["memory"]["peak_rss_per_observation"] for r in results])
row("native_peak_rss_per_observation",
    [r["memory"]["native_peak_rss_per_observation"] for r in results])
PY
