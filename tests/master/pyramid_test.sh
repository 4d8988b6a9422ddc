#!/usr/bin/env bash
# Coarse to fine from a start several pixels off (docs/design.md "Coarse to
# fine"), end to end through dpba_master:
# - the small preset (seed 1) with per-frame noise of 1.5 deg and 2 cm
#   (about 4.5 px): single-level pba does not come back (measured 144 mm
#   ATE, 100x the sub-pixel start's), 4 levels end within 1.05x of pba from
#   the preset's sub-pixel start (measured 1.39 against 1.43 mm; on seed 3
#   they do not: 5.12 against 2.18 mm, docs/accuracy.md);
# - the tiny preset (seed 3) with 3.4 deg and 8 cm per frame, dpba on 2
#   workers: one level stays off (measured 247 mm), 3 levels (20 + 20 + 40
#   outer iterations) come back (measured 13.1 mm).
# Usage: pyramid_test.sh BIN_DIR WORK_DIR
set -uo pipefail
bin=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../../deploy/mpi_env.sh"
source "$here/../support/checks.sh"

rm -rf "$work"
mkdir -p "$work"
cd "$work" || exit 1
synth() {  # synth OUT PRESET SEED ROTATION_DEG TRANSLATION_M
  "$bin/dpba_synth" --preset "$2" --seed "$3" --out "$1" \
    --set drift.frame_rotation_sigma_deg="$4" \
    --set drift.frame_translation_sigma="$5" >"$1.log" 2>&1
}
run() {  # run NP MAP LEVELS OUT [ARGS...] -> exit code of the run
  local np=$1 map=$2 levels=$3 out=$4
  shift 4
  printf 'map: %s\noutput: %s\npba:\n  pyramid:\n    levels: %s\n' \
    "$map" "$out" "$levels" >"$out.yaml"
  timeout 300 mpirun -np "$np" --oversubscribe "$bin/dpba_master" "$out.yaml" \
    "$@" >"$out.out" 2>"$out.err"
}
ate() {  # ate OUT STAGE: the stage's ATE RMSE in metrics.json
  python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['ate'][sys.argv[2]]['rmse'])" \
    "$1/metrics.json" "$2"
}
below() {  # below A FACTOR B: A < FACTOR * B
  python3 -c "import sys; a, f, b = map(float, sys.argv[1:]); sys.exit(0 if a < f * b else 1)" "$@"
}

check "dpba_synth writes the small scene" synth small_sub small 1 0 0
check "dpba_synth writes the wide small scene" synth small_wide small 1 1.5 0.02
run 1 small_sub 1 sub --set pba.max_iterations=60
check "pba from the sub-pixel start exits 0" test $? -eq 0
run 1 small_wide 1 single --set pba.max_iterations=60
check "single-level pba exits 0" test $? -eq 0
run 1 small_wide 4 pyramid --set pba.pyramid.coarse_max_iterations=40
check "pba on 4 levels exits 0" test $? -eq 0
sub=$(ate sub pba)
single=$(ate single pba)
pyramid=$(ate pyramid pba)
echo "small preset ATE: sub-pixel start $sub m, wide start single level $single m, 4 levels $pyramid m"
check "single-level pba does not come back from the wide start" below "$(python3 -c "print(10 * $sub)")" 1 "$single"
check "4 levels end within 1.05x of the sub-pixel start" below "$pyramid" 1.05 "$sub"
check "metrics.json lists the coarse levels" python3 - pyramid/metrics.json <<'PY'
import json, sys
pba = json.load(open(sys.argv[1]))["stages"]["pba"]
for level in (3, 2, 1):
    assert 0 < pba[f"level{level}_iterations"] <= 40, pba
    assert pba[f"level{level}_time_per_iteration_s"] > 0, pba
PY

check "dpba_synth writes the wide tiny scene" synth tiny_wide tiny 3 3.4 0.08
run 3 tiny_wide 1 dpba_single --set dpba.max_outer_iterations=40 \
  --set dpba.coarse_outer_iterations=20
check "single-level dpba exits 0" test $? -eq 0
check "a coarse level's iterations without a pyramid are a warning" \
  contains dpba_single.err "dpba.coarse_outer_iterations has no effect: pba.pyramid.levels is 1"
run 3 tiny_wide 3 dpba_pyramid --set dpba.max_outer_iterations=40 \
  --set dpba.coarse_outer_iterations=20
check "dpba on 3 levels exits 0 ($(tail -n 2 dpba_pyramid.err | tr '\n' ' '))" test $? -eq 0
dpba_single=$(ate dpba_single dpba)
dpba_pyramid=$(ate dpba_pyramid dpba)
echo "tiny preset ATE, dpba on 2 workers: single level $dpba_single m, 3 levels $dpba_pyramid m"
check "dpba on 3 levels comes back where one level does not" below "$dpba_pyramid" 0.2 "$dpba_single"
check "dpba on 3 levels ends below 20 mm" below "$dpba_pyramid" 1 0.02
check "dpba runs 20 outer iterations on each coarse level" python3 - dpba_pyramid/metrics.json <<'PY'
import json, sys
dpba = json.load(open(sys.argv[1]))["stages"]["dpba"]
assert dpba["level2_outer_iterations"] == 20, dpba
assert dpba["level1_outer_iterations"] == 20, dpba
assert dpba["outer_iterations"] == 80, dpba
PY
check "dpba logs the level changes" contains dpba_pyramid.err "pyramid level 0 from outer iteration 41"
check "dpba uses pba.pyramid.levels" not_contains dpba_pyramid.err "pba.pyramid.levels has no effect"
finish_checks pyramid_test
