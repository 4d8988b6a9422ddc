#!/usr/bin/env bash
# The central pba on a TUM RGB-D sequence in its published layout (fr1_rpy:
# docs/import.md "pba on TUM RGB-D fr1_rpy"): every 3rd image a keyframe,
# loops off, outlier threshold 7, pgo and augmentation off, single level
# (60 LM iterations) or a 3-level pyramid (40 per coarse level, 60 at full
# resolution).
#   policy: from the drifted start of bench/tum_import.sh (drift seeds 1
#     and 2), the import's grey-level check (default), no check
#     (observations.max_intensity_difference=1e9: depth and visibility
#     only), and no check with pba's re-association before the full level
#     (pba.pyramid.reassociation_threshold 5 and 6).
#   minimum: from the ground truth, where the cost's minimum lies: single
#     level (60 iterations, and to convergence: function_tolerance 0, 300
#     at most), 2 levels, and 3 levels with 10 and 40 iterations per coarse
#     level on the whole map; then 3 levels on parts of it
#     (bench/map_subset.py): the top and bottom half of the rows (rolling
#     shutter), the keyframes turning slower and faster than 55 deg/s
#     (rolling shutter, motion blur), the pixels within 160 px of the
#     principal point (lens distortion), a random fifth of the observations
#     (the control for a part of that size), and on the map with every
#     image a keyframe. Each result's error against the ground truth
#     shifted in time (clock offset), against the angular speed, and the
#     coupling of relative rotation and translation errors
#     (bench/tum_pose_error.py) goes to RUN.error.txt.
# Prints and writes (tum_pba.csv) per run: part, run, start, observations
# after pba, ATE at the start, after the coarse levels and after pba (m),
# final cost (eq. 1, over the run's own observations), LM iterations at
# full resolution.
# Usage: bench/tum_pba.sh TUM_DIR [OUT_DIR] [PART ...]
#   PART: policy, minimum (default: both). DPBA_BIN_DIR overrides build/bin;
#   DPBA_TUM_CAMERA the camera file (default deploy/cameras/tum_fr1.yaml).
#   One run after the other, each 1 to 5 minutes on 2 cores.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${DPBA_BIN_DIR:-$root/build/bin}
python=/usr/bin/python3
[ -x "$python" ] || python=python3
if [ $# -lt 1 ] || [ ! -f "$1/rgb.txt" ]; then
  echo "usage: bench/tum_pba.sh TUM_DIR [OUT_DIR] [PART ...]" >&2
  exit 2
fi
tum=$(realpath "$1")
out=$(realpath -m "${2:-$root/out/bench/tum_pba}")
shift $(($# >= 2 ? 2 : 1))
parts=("$@")
[ ${#parts[@]} -gt 0 ] || parts=(policy minimum)
camera=${DPBA_TUM_CAMERA:-$root/deploy/cameras/tum_fr1.yaml}
mkdir -p "$out"

drift=(--set drift.rotation_sigma_deg=0.05 --set drift.translation_sigma=0.1
  --set drift.frame_rotation_sigma_deg=0.02
  --set drift.frame_translation_sigma=0.001)
# import_map NAME [--set ...]: the map OUT_DIR/NAME unless it is there.
import_map() {
  local name=$1
  shift
  [ -f "$out/$name/map.yaml" ] && return
  "$bin/dpba_import" --tum "$tum" --calibration "$camera" --out "$out/$name" \
    --set keyframes.every=3 --set loops.enabled=false "$@" \
    >"$out/$name.import.log" 2>&1
}
cat >"$out/single.yaml" <<EOF
solver: pba
photometric:
  outlier_threshold: 7
pgo:
  enabled: false
augmentation:
  enabled: false
pba:
  max_iterations: 60
EOF
sed 's/^  max_iterations: 60$/  max_iterations: 60\n  pyramid:\n    levels: 3\n    coarse_max_iterations: 40/' \
  "$out/single.yaml" >"$out/pyramid.yaml"

csv="$out/tum_pba.csv"
echo "part,run,start,observations,ate_start_m,ate_coarse_m,ate_pba_m,final_cost,iterations" >"$csv"
# run PART NAME CONFIG MAP START [--set ...]
run() {
  local part=$1 name=$2 config=$3 map=$4 start=$5
  shift 5
  "$bin/dpba_master" "$out/$config.yaml" --set "map=$out/$map" \
    --set "output=$out/$name" "$@" >"$out/$name.log" 2>&1
  "$python" - "$out/$name" "$part" "$name" "$start" >>"$csv" <<'EOF'
import csv, json, sys
run = sys.argv[1]
m = json.load(open(run + "/metrics.json"))
observations = sum(1 for _ in open(run + "/map/observations.csv")) - 1
# The full level's iteration 0: the state the coarse levels reached.
coarse = next(csv.DictReader(open(run + "/convergence.csv")))["ate"]
pba = m["stages"]["pba"]
print(",".join(sys.argv[2:5] + [str(observations), f"{m['ate']['init']['rmse']:.6g}",
               f"{float(coarse):.6g}", f"{m['ate']['pba']['rmse']:.6g}",
               f"{pba['final_cost']:.6g}", str(int(pba["iterations"]))]))
EOF
  tail -n 1 "$csv"
  if [ "$start" = gt ]; then
    "$python" "$root/bench/tum_pose_error.py" "$out/$name/trajectory_pba.tum" \
      "$tum/groundtruth.txt" >"$out/$name.error.txt"
  fi
}

for part in "${parts[@]}"; do
  case $part in
    policy)
      for seed in 1 2; do
        import_map "drift${seed}_check" "${drift[@]}" --set "drift.seed=$seed"
        import_map "drift${seed}_nocheck" "${drift[@]}" --set "drift.seed=$seed" \
          --set observations.max_intensity_difference=1e9
        for check in check nocheck; do
          run policy "seed${seed}_${check}_single" single "drift${seed}_$check" \
            "drift$seed"
          run policy "seed${seed}_${check}_pyramid" pyramid \
            "drift${seed}_$check" "drift$seed"
        done
        for threshold in 5 6; do
          run policy "seed${seed}_reassociation${threshold}_pyramid" pyramid \
            "drift${seed}_nocheck" "drift$seed" \
            --set "pba.pyramid.reassociation_threshold=$threshold"
        done
      done
      ;;
    minimum)
      import_map gt
      run minimum gt_single single gt gt
      run minimum gt_single_converged single gt gt \
        --set pba.max_iterations=300 --set pba.function_tolerance=0
      run minimum gt_pyramid2 pyramid gt gt --set pba.pyramid.levels=2
      run minimum gt_pyramid_coarse10 pyramid gt gt \
        --set pba.pyramid.coarse_max_iterations=10
      run minimum gt_pyramid pyramid gt gt
      subsets=("rows_0_240 --rows 0 240" "rows_240_480 --rows 240 480"
        "slow --angular-speed 0 55" "fast --angular-speed 55 1000"
        "radius160 --max-radius 160" "fraction20 --fraction 0.2")
      for subset in "${subsets[@]}"; do
        read -r name arguments <<<"$subset"
        # shellcheck disable=SC2086
        "$python" "$root/bench/map_subset.py" "$out/gt" "$out/gt_$name" \
          $arguments --groundtruth "$tum/groundtruth.txt" >/dev/null
        run minimum "gt_${name}_pyramid" pyramid "gt_$name" gt
      done
      import_map gt_every1 --set keyframes.every=1
      run minimum gt_every1_pyramid pyramid gt_every1 gt
      ;;
    *)
      echo "tum_pba.sh: unknown part $part (policy, minimum)" >&2
      exit 2
      ;;
  esac
done
column -s, -t <"$csv"
echo "tum_pba.sh: wrote $csv"
