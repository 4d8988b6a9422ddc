#!/usr/bin/env bash
# End-to-end test of `mpirun -np N dpba_master config.yaml` on a generated
# scene: outputs at several rank counts, and clean nonzero exits (no hang)
# on bad input. Usage: dpba_master_test.sh BIN_DIR WORK_DIR
set -uo pipefail
bin=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../../deploy/mpi_env.sh"

source "$here/../support/checks.sh"
run_master() {  # run_master NP CONFIG LOG [ARGS...] -> exit code of mpirun
  local np=$1 config=$2 log=$3
  shift 3
  timeout 120 mpirun -np "$np" --oversubscribe "$bin/dpba_master" "$config" "$@" >"$log.out" 2>"$log.err"
}

rm -rf "$work"
mkdir -p "$work"
"$bin/dpba_synth" --preset tiny --seed 3 --out "$work/map" >/dev/null || {
  echo "FAIL: dpba_synth could not generate the test scene" >&2
  exit 1
}

# -np 1 runs the central pba, -np 3 dpba on 2 workers (20 outer iterations).
for np in 1 3; do
  solver=pba
  [ "$np" -gt 1 ] && solver=dpba
  printf 'map: map\noutput: out_np%s\ndpba:\n  max_outer_iterations: 20\n' "$np" >"$work/config_np$np.yaml"
  run_master "$np" "$work/config_np$np.yaml" "$work/np$np"
  code=$?
  check "np=$np exits 0 (got $code; $(tail -n 3 "$work/np$np.err" | tr '\n' ' '))" test "$code" -eq 0
  out="$work/out_np$np"
  for file in config.yaml trajectory_init.tum trajectory_pgo.tum trajectory_$solver.tum \
      convergence.csv points.ply metrics.json map/map.yaml; do
    check "np=$np writes $file" test -s "$out/$file"
  done
  check "np=$np metrics list every rank and an init ATE" python3 - "$out/metrics.json" "$np" "$solver" <<'PY'
import json, sys
metrics = json.load(open(sys.argv[1]))
np = int(sys.argv[2])
solver = sys.argv[3]
assert [r["rank"] for r in metrics["ranks"]] == list(range(np)), metrics["ranks"]
assert all(r["peak_rss_bytes"] > 0 for r in metrics["ranks"])
assert metrics["map"]["frames"] > 0 and metrics["map"]["observations"] > 0
for stage in ("init", "pgo", solver):
    ate = metrics["ate"][stage]
    assert ate["pairs"] == metrics["map"]["frames"], (stage, ate)
    assert 0.0 < ate["rmse"] < 10.0, (stage, ate)
assert metrics["ate"][solver]["rmse"] < metrics["ate"]["pgo"]["rmse"], metrics["ate"]
if solver == "pba":
    pba = metrics["stages"]["pba"]
    assert pba["ran"] and pba["final_cost"] < pba["initial_cost"], pba
    assert pba["termination"] in ("CONVERGENCE", "NO_CONVERGENCE"), pba
    assert pba["message"], pba
else:
    dpba = metrics["stages"]["dpba"]
    assert dpba["outer_iterations"] == 20, dpba
    assert dpba["final_global_cost"] < dpba["initial_global_cost"], dpba
    assert all(r["bytes_received"] > 0 for r in metrics["ranks"][1:]), metrics["ranks"]
assert metrics["stages"]["pgo"]["termination"] == "CONVERGENCE", metrics["stages"]["pgo"]
assert metrics["stages"]["augment"]["observations_added"] > 0
PY
  check "np=$np records the stages applied in the refined map" \
    grep -qx "applied: \[pgo, augment, $solver\]" "$out/map/provenance.yaml"
  check "np=$np leaves no staging folder" test ! -e "$out/.running" -a ! -e "$out/failed_run"
  check "np=$np prints the result table" contains "$work/np$np.out" "ATE rmse"
  if [ "$np" -gt 1 ]; then
    check "np=$np writes clusters.csv for its workers" \
      test "$(tail -n +2 "$out/clusters.csv" | cut -d, -f2 | sort -u | wc -l)" -eq $((np - 1))
  else
    check "np=1 does not cluster" test ! -e "$out/clusters.csv"
  fi
  check "np=$np trajectory has one pose per keyframe" \
    test "$(grep -vc '^#' "$out/trajectory_init.tum")" -eq \
    "$(python3 -c "import json;print(json.load(open('$out/metrics.json'))['map']['frames'])")"
done

# The command line: --help lists every config key with its default, an
# unknown option is a usage error, --print-config prints and runs nothing,
# --set overrides, and logging.level reaches the workers.
timeout 60 mpirun -np 2 --oversubscribe "$bin/dpba_master" --help >"$work/help.out" 2>&1
check "--help exits 0 (got $?)" test $? -eq 0
for key in pba.max_iterations clustering.num_clusters logging.level points_colour "--set" "--print-config"; do
  check "--help lists $key" contains "$work/help.out" "$key"
done
run_master 1 "$work/config_np1.yaml" "$work/bad_option" --no-such-option
code=$?
check "an unknown option exits 2 (got $code)" test "$code" -eq 2
check "an unknown option is named" contains "$work/bad_option.err" "no-such-option"
run_master 3 "$work/config_np1.yaml" "$work/print" --print-config --set pba.max_iterations=7
code=$?
check "--print-config exits 0 (got $code)" test "$code" -eq 0
check "--print-config shows the override" grep -q "max_iterations: 7" "$work/print.out"
printf 'map: map\noutput: out_set\nclustering:\n  seed: 4\n' >"$work/config_set.yaml"
run_master 1 "$work/config_set.yaml" "$work/set" --set pba.max_iterations=2 --set logging.level=debug
check "--set run exits 0" test $? -eq 0
check "--set pba.max_iterations=2 is applied" python3 -c "
import json, sys
assert json.load(open('$work/out_set/metrics.json'))['stages']['pba']['iterations'] <= 2"
check "a key without effect is a warning" contains "$work/set.err" "clustering.seed has no effect"
run_master 3 "$work/config_np3.yaml" "$work/debug" --set logging.level=debug --set dpba.max_outer_iterations=1 --set output="$work/out_debug"
check "logging.level reaches the workers" contains "$work/debug.err" "worker 2] \[debug\] log level debug"

# dpba against pba on the same map: within 1% of pba's cost and 5% of its
# ATE after 20 outer iterations; side by side in dpba_compare; below the
# nogauge baseline's global cost after as many iterations; the same clusters
# on 2 and on 4 workers give the same poses.
check "dpba is close to pba on the same map" python3 - "$work/out_np1/metrics.json" "$work/out_np3/metrics.json" <<'PY'
import json, sys
pba = json.load(open(sys.argv[1]))
dpba = json.load(open(sys.argv[2]))
cost = dpba["stages"]["dpba"]["final_global_cost"] / pba["stages"]["pba"]["final_cost"]
ate = dpba["ate"]["dpba"]["rmse"] / pba["ate"]["pba"]["rmse"]
print("dpba/pba cost %.4f ATE %.4f" % (cost, ate))
assert cost < 1.01 and ate < 1.05, (cost, ate)
PY
python3 "$here/../../tools/dpba_compare.py" "$work/out_np3" "$work/out_np1" >"$work/compare.out" 2>&1
check "dpba_compare exits 0 (got $?)" test $? -eq 0
check "dpba_compare prints the dpba row" grep -q "^  dpba " "$work/compare.out"
check "dpba_compare prints the pba row" grep -q "^  pba " "$work/compare.out"
# Gauge-aware against nogauge: 4 clusters on 2 workers, 20 outer iterations
# (with 2 clusters the gauge has too little to do: both end within 2e-5).
for gauge in true false; do
  run_master 3 "$work/config_np3.yaml" "$work/gauge_$gauge" --set clustering.num_clusters=4 \
    --set dpba.consensus.gauge=$gauge --set output="$work/out_gauge_$gauge"
  check "4 clusters with gauge: $gauge run" test $? -eq 0
done
check "gauge-aware consensus ends below nogauge" python3 - "$work/out_gauge_true/metrics.json" "$work/out_gauge_false/metrics.json" <<'PY'
import json, sys
gauge, nogauge = (json.load(open(p))["stages"]["dpba"] for p in sys.argv[1:])
assert gauge["outer_iterations"] == nogauge["outer_iterations"] == 20
print("global cost gauge %.6e nogauge %.6e" % (gauge["final_global_cost"], nogauge["final_global_cost"]))
assert gauge["final_global_cost"] < nogauge["final_global_cost"]
PY
# 6 ranks: 5 clusters of 8 host frames on this 40-frame scene share most of
# their frames; dpba then levels off about 1.2% above pba's cost and 10-17%
# above its ATE (measured over 100 and 250 outer iterations), so the bounds
# here are 2% and 20% after 60.
run_master 6 "$work/config_np3.yaml" "$work/np6" --set dpba.max_outer_iterations=60 \
  --set output="$work/out_np6"
check "np=6 runs dpba on 5 workers" test $? -eq 0
check "np=6 dpba is close to pba" python3 - "$work/out_np1/metrics.json" "$work/out_np6/metrics.json" <<'PY'
import json, sys
pba = json.load(open(sys.argv[1]))
dpba = json.load(open(sys.argv[2]))
assert len(dpba["ranks"]) == 6 and dpba["stages"]["dpba"]["clusters"] == 5
cost = dpba["stages"]["dpba"]["final_global_cost"] / pba["stages"]["pba"]["final_cost"]
ate = dpba["ate"]["dpba"]["rmse"] / pba["ate"]["pba"]["rmse"]
print("np=6 dpba/pba cost %.4f ATE %.4f" % (cost, ate))
assert cost < 1.02 and ate < 1.20, (cost, ate)
PY
for np in 3 5; do
  run_master "$np" "$work/config_np3.yaml" "$work/workers$np" --set clustering.num_clusters=4 \
    --set dpba.max_outer_iterations=3 --set output="$work/out_workers$np"
  check "4 clusters on $((np - 1)) workers run" test $? -eq 0
done
check "the result does not depend on how many workers hold the clusters" \
  cmp -s "$work/out_workers3/trajectory_dpba.tum" "$work/out_workers5/trajectory_dpba.tum"
printf 'map: map\noutput: out_solver\nsolver: dpba\n' >"$work/config_solver.yaml"
run_master 1 "$work/config_solver.yaml" "$work/solver_np1"
check "solver: dpba without workers exits 1" test $? -eq 1
check "solver: dpba without workers says why" contains "$work/solver_np1.err" "dpba needs workers"

# A refined map records what was applied: pgo and augment are not applied
# twice on it.
printf 'map: out_np1/map\noutput: out_again\n' >"$work/config_again.yaml"
run_master 1 "$work/config_again.yaml" "$work/again" --set pba.max_iterations=2
check "a run on the refined map exits 0" test $? -eq 0
check "pgo is not applied twice" python3 -c "
import json
stages = json.load(open('$work/out_again/metrics.json'))['stages']
for name in ('pgo', 'augment'):
    assert not stages[name]['ran'] and 'already applied' in stages[name]['skipped_reason'], stages[name]
assert stages['pba']['ran']"
check "the skip is logged" contains "$work/again.err" "pgo skipped: already applied"

# A stage that fails ends the run nonzero, names the stage, and leaves the
# earlier outputs in the folder untouched.
(cd "$work/out_np3" && find . -type f -not -path './failed_run/*' -exec md5sum {} + | sort -k2) >"$work/before.md5"
run_master 3 "$work/config_np3.yaml" "$work/stage_fails" --set clustering.num_clusters=1000
code=$?
check "a failed stage exits 1 (got $code)" test "$code" -eq 1
check "a failed stage is named with its error" contains "$work/stage_fails.err" "cluster failed: .*1000 clusters"
(cd "$work/out_np3" && find . -type f -not -path './failed_run/*' -exec md5sum {} + | sort -k2) >"$work/after.md5"
check "a failed run leaves the earlier outputs untouched" cmp -s "$work/before.md5" "$work/after.md5"
check "a failed run keeps its own outputs in failed_run/" python3 -c "
import json
stages = json.load(open('$work/out_np3/failed_run/metrics.json'))['stages']
assert stages['cluster']['failed'] and '1000 clusters' in stages['cluster']['message'], stages['cluster']"
check "the result table marks the failed stage" contains "$work/stage_fails.out" "cluster  FAILED"

# The effective config is itself a valid config.
cp "$work/out_np1/config.yaml" "$work/effective.yaml"
run_master 1 "$work/effective.yaml" "$work/effective"
check "effective config runs again" test $? -eq 0

expect_failure() {  # expect_failure NAME NP CONFIG MESSAGE...
  local name=$1 np=$2 config=$3
  shift 3
  run_master "$np" "$config" "$work/$name"
  local code=$?
  check "$name: nonzero exit (got $code)" test "$code" -ne 0 -a "$code" -ne 124
  for message in "$@"; do
    check "$name: message names '$message'" contains "$work/$name.err" "$message"
  done
  check "$name: no stack trace or signal" bash -c "! grep -qiE 'segmentation|core dumped|terminate called|Signal:' '$work/$name.err'"
}

for np in 1 3; do
  expect_failure "missing_config_np$np" "$np" "$work/absent.yaml" "absent.yaml" "not found"
  printf 'map: map\noutput: o\nmapp: x\n' >"$work/unknown_key.yaml"
  expect_failure "unknown_key_np$np" "$np" "$work/unknown_key.yaml" "unknown_key.yaml:3" "'mapp'"
  printf 'map: nowhere\noutput: o\n' >"$work/missing_map.yaml"
  expect_failure "missing_map_np$np" "$np" "$work/missing_map.yaml" "nowhere"
done

cp -r "$work/map" "$work/bad_map"
sed -i '3s/^\([0-9]*\),\([0-9]*\),/\1,999999,/' "$work/bad_map/points.csv"
printf 'map: bad_map\noutput: o_bad\n' >"$work/bad_map.yaml"
expect_failure "unknown_host_np3" 3 "$work/bad_map.yaml" "points.csv:3" "host"
check "failed run writes no metrics" test ! -e "$work/o_bad/metrics.json"

finish_checks dpba_master_test
