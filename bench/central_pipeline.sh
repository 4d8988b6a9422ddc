#!/usr/bin/env bash
# Runs the central pipeline (init, pgo, augment, pba) on a generated preset
# and prints the ATE of each stage and pba's ratio to pgo, as the paper's
# Table 1 row. Usage: bench/central_pipeline.sh [PRESET] [SEED] [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
preset=${1:-small}
seed=${2:-1}
out=$(realpath -m "${3:-$root/out/bench/central_$preset}")
source "$root/deploy/mpi_env.sh"
mkdir -p "$out"
[ -f "$out/map/map.yaml" ] || "$root/build/bin/dpba_synth" --preset "$preset" --seed "$seed" --out "$out/map"
printf 'map: map\noutput: result\n' >"$out/config.yaml"
mpirun -np 1 "$root/build/bin/dpba_master" "$out/config.yaml" >"$out/run.log" 2>&1
python3 - "$out/result/metrics.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
ate = {k: v["rmse"] for k, v in m["ate"].items()}
pba = m["stages"]["pba"]
print("stage,ate_rmse_m")
for stage in ("init", "pgo", "pba"):
    if stage in ate:
        print(f"{stage},{ate[stage]:.6f}")
if "pgo" in ate and "pba" in ate:
    print(f"pba_over_pgo,{ate['pba'] / ate['pgo']:.3f}")
print(f"observations_added,{m['stages']['augment'].get('observations_added', 0):.0f}")
print(f"pba_iterations,{pba['iterations']:.0f}")
print(f"pba_time_per_iteration_s,{pba['time_per_iteration_s']:.3f}")
print(f"pba_cost,{pba['initial_cost']:.6g},{pba['final_cost']:.6g}")
PY
