#!/usr/bin/env bash
# dpba_import on a TUM RGB-D sequence in its published layout at several
# keyframe densities, from the ground truth with the seeded drift of the
# fr1_rpy measurements (0.05 deg and 2 mm per keyframe step), loops on.
# Prints and writes (tum_import.csv) per density: images, keyframes,
# points, observations per point, loop candidates considered / skipped as
# co-visible / measured / accepted, connected components, the import's
# wall time and its phases (images, keyframes, depth, points, loop
# features, observations, loops, writing).
# Usage: bench/tum_import.sh TUM_DIR [OUT_DIR] [DENSITY ...]
#   TUM_DIR holds rgb.txt, depth.txt and groundtruth.txt; DENSITY is a
#   keyframes.every value (n: every n-th image) or "rule" (DSO's flow and
#   brightness rule, the default); default densities: 6 rule 2.
#   DPBA_BIN_DIR overrides build/bin; DPBA_TUM_CAMERA the camera file
#   (default deploy/cameras/tum_fr1.yaml).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${DPBA_BIN_DIR:-$root/build/bin}
if [ $# -lt 1 ] || [ ! -f "$1/rgb.txt" ]; then
  echo "usage: bench/tum_import.sh TUM_DIR [OUT_DIR] [DENSITY ...]" >&2
  exit 2
fi
tum=$(realpath "$1")
out=$(realpath -m "${2:-$root/out/bench/tum_import}")
shift $(($# >= 2 ? 2 : 1))
densities=("$@")
[ ${#densities[@]} -gt 0 ] || densities=(6 rule 2)
camera=${DPBA_TUM_CAMERA:-$root/deploy/cameras/tum_fr1.yaml}
mkdir -p "$out"

csv="$out/tum_import.csv"
echo "density,images,keyframes,points,observations_per_point,loops_considered,loops_skipped_covisible,loops_measured,loops_accepted,components,ate_init_m,import_s,images_s,keyframes_s,depth_s,points_s,loop_features_s,observations_s,loops_s,writing_s" >"$csv"
for density in "${densities[@]}"; do
  run="$out/density_$density"
  mkdir -p "$run"
  sets=()
  [ "$density" = rule ] || sets=(--set "keyframes.every=$density")
  start=$(date +%s.%N)
  "$bin/dpba_import" --tum "$tum" --calibration "$camera" --out "$run/map" \
    --set drift.rotation_sigma_deg=0.05 --set drift.translation_sigma=0.1 \
    --set drift.frame_rotation_sigma_deg=0.02 \
    --set drift.frame_translation_sigma=0.001 "${sets[@]}" \
    >"$run/import.log" 2>&1
  seconds=$(python3 -c "print(round($(date +%s.%N) - $start, 2))")
  python3 - "$run/import.log" "$density" "$seconds" >>"$csv" <<'EOF'
import re, sys
log = open(sys.argv[1]).read()
def grab(pattern, group=1):
    m = re.search(pattern, log)
    if not m:
        sys.exit(f"tum_import.sh: '{pattern}' not in {sys.argv[1]}")
    return m.group(group)
wrote = re.search(r"wrote .*?: (\d+) keyframes of (\d+) images, (\d+) points .*?"
                  r"\(([\d.]+) per point\), (\d+) connected", log)
if not wrote:
    sys.exit(f"tum_import.sh: no summary in {sys.argv[1]}")
loops = [grab(r"loops: (\d+) candidates considered"),
         grab(r"(\d+) skipped as co-visible"), grab(r"(\d+) measured"),
         grab(r"(\d+) accepted")]
ate = grab(r"RMSE ([-+.e0-9]+) m")
times = re.search(r"times: images ([\d.]+) s, keyframes ([\d.]+) s, depth "
                  r"([\d.]+) s, points ([\d.]+) s, loop features ([\d.]+) s, "
                  r"observations ([\d.]+) s, loops ([\d.]+) s, writing "
                  r"([\d.]+) s", log)
if not times:
    sys.exit(f"tum_import.sh: no phase times in {sys.argv[1]}")
print(",".join([sys.argv[2], wrote.group(2), wrote.group(1), wrote.group(3),
                wrote.group(4)] + loops + [wrote.group(5), ate, sys.argv[3]] +
               list(times.groups())))
EOF
done
column -s, -t <"$csv"
echo "tum_import.sh: wrote $csv"
