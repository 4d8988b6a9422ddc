#!/usr/bin/env bash
# The whole system on real images: EuRoC V1_01 (100 stereo keyframes,
# Vicon ground truth) imported with the ground-truth poses perturbed by
# dpba_import's seeded odometry-like drift (a random walk per keyframe step
# plus small per-frame noise), then pgo, augment and pba, and dpba with 3
# clusters, per drift size. Prints and writes the ATE table (init / pgo /
# pba / dpba, m) with the import's and the solvers' times, and plots every
# run's trajectories against the ground truth. The solvers run with
# deploy/configs/euroc.yaml's options.
# Usage: bench/euroc_pipeline.sh EUROC_DIR [OUT_DIR] [DRIFT ...]
#   EUROC_DIR holds cam0/, cam1/ and groundtruth_cam0.tum (the EuRoC
#   layout); DRIFT is rotation_sigma_deg:translation_sigma per keyframe step
#   (default: 0.05:0.005 0.1:0.01, the two sizes of the report; a longer
#   list such as 0.2:0.02 0.4:0.04 finds where the pipeline stops
#   converging). Per-frame noise: 0.02 deg and 2 mm per axis. DPBA_BIN_DIR
#   overrides build/bin; DPBA_OUTER_ITERATIONS dpba's outer iterations
#   (default Table 4's 250; dpba stops earlier once the global cost
#   changes by less than 1e-7 relative between outer iterations).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${DPBA_BIN_DIR:-$root/build/bin}
if [ $# -lt 1 ] || [ ! -d "$1/cam0" ]; then
  echo "usage: bench/euroc_pipeline.sh EUROC_DIR [OUT_DIR] [DRIFT ...]" >&2
  exit 2
fi
euroc=$(realpath "$1")
out=$(realpath -m "${2:-$root/out/bench/euroc_pipeline}")
shift $(($# >= 2 ? 2 : 1))
drifts=("$@")
[ ${#drifts[@]} -gt 0 ] || drifts=(0.05:0.005 0.1:0.01)
outer=${DPBA_OUTER_ITERATIONS:-250}
source "$root/deploy/mpi_env.sh"
mkdir -p "$out"

csv="$out/euroc_pipeline.csv"
echo "drift,loops,components,observations,import_s,import_depth_s,import_observations_s,import_loops_s,ate_init_m,ate_pgo_m,ate_pba_m,ate_dpba_m,pba_s,dpba_s" >"$csv"
for drift in "${drifts[@]}"; do
  rotation=${drift%%:*}
  translation=${drift##*:}
  run="$out/drift_$drift"
  mkdir -p "$run"
  start=$(date +%s.%N)
  "$bin/dpba_import" --images "$euroc/cam0" --stereo_images "$euroc/cam1" \
    --calibration "$euroc/cam0/sensor.yaml" \
    --stereo_calibration "$euroc/cam1/sensor.yaml" \
    --poses "$euroc/groundtruth_cam0.tum" \
    --groundtruth "$euroc/groundtruth_cam0.tum" --out "$run/map" \
    --set association.skip_images_without_pose=true --set keyframes.every=1 \
    --set drift.rotation_sigma_deg="$rotation" \
    --set drift.translation_sigma="$translation" \
    --set drift.frame_rotation_sigma_deg=0.02 \
    --set drift.frame_translation_sigma=0.002 >"$run/import.log" 2>&1
  import_s=$(python3 -c "print($(date +%s.%N) - $start)")
  for solver in pba dpba; do
    mkdir -p "$run/$solver"
    printf 'map: %s\noutput: result\nsolver: %s\nclustering:\n  num_clusters: 3\ndpba:\n  max_outer_iterations: %s\n  function_tolerance: 1e-7\n' \
      "$run/map" "$solver" "$outer" >"$run/$solver/config.yaml"
    cat "$root/deploy/configs/euroc.yaml" >>"$run/$solver/config.yaml"
    ranks=1
    [ "$solver" = dpba ] && ranks=4
    if ! (cd "$run/$solver" &&
        mpirun -np "$ranks" "$bin/dpba_master" config.yaml >run.log 2>&1); then
      echo "euroc_pipeline: $solver at drift $drift failed, see $run/$solver/run.log" >&2
      exit 1
    fi
    /usr/bin/python3 "$root/tools/dpba_plot.py" "$run/$solver/result" >/dev/null
  done
  python3 - "$run" "$drift" "$import_s" >>"$csv" <<'PY'
import json, re, sys
run, drift, import_s = sys.argv[1], sys.argv[2], float(sys.argv[3])
pba = json.load(open(f"{run}/pba/result/metrics.json"))
dpba = json.load(open(f"{run}/dpba/result/metrics.json"))
log = open(f"{run}/import.log").read()
loops = re.search(r"loops: .*? (\d+) accepted", log).group(1)
times = dict(re.findall(r"([a-z ]+) ([0-9.]+) s", log.split("import: times: ")[1].splitlines()[0]))
times = {k.strip(): v for k, v in times.items()}
ate = {k: v["rmse"] for k, v in pba["ate"].items()}
m = pba["map"]
print(f"{drift},{loops},{m['graph_components']},{m['observations']},"
      f"{import_s:.1f},{times['depth']},{times['observations']},{times['loops']},"
      f"{ate['init']:.4f},{ate['pgo']:.4f},{ate['pba']:.4f},"
      f"{dpba['ate']['dpba']['rmse']:.4f},"
      f"{pba['stages']['pba']['time_s']:.1f},{dpba['stages']['dpba']['time_s']:.1f}")
PY
  tail -1 "$csv"
done
column -s, -t "$csv"
echo "table: $csv; trajectory plots: $out/drift_*/{pba,dpba}/result/*.png"
