#!/usr/bin/env bash
# The dpba benchmark scripts on the tiny scene with the fewest iterations,
# so that they keep working: bench/dpba_memory.sh (L = 1 and 3) and
# bench/dpba_convergence.sh (2 outer iterations) write their tables, with a
# row per run and ratios that are numbers, and their plots. The figures
# themselves come from full runs, not from here.
# Usage: dpba_bench_scripts_test.sh BIN_DIR WORK_DIR
set -uo pipefail
bin=$1
work=$2
root=$(cd "$(dirname "$0")/../.." && pwd)
export DPBA_BIN_DIR=$bin

source "$root/tests/support/checks.sh"

rm -rf "$work"
mkdir -p "$work"
"$bin/dpba_synth" --preset tiny --seed 2 --out "$work/map" >/dev/null || {
  echo "FAIL: dpba_synth could not generate the test scene" >&2
  exit 1
}

DPBA_MEMORY_CLUSTERS="3 5" DPBA_MEMORY_OUTER=1 DPBA_MEMORY_PBA=2 \
  timeout 300 "$root/bench/dpba_memory.sh" "$work/memory" tiny="$work/map" >"$work/memory.out" 2>&1
check "dpba_memory.sh exits 0 (got $?; $(tail -n 3 "$work/memory.out" | tr '\n' ' '))" test $? -eq 0
check "dpba_memory.sh writes memory.png" test -s "$work/memory/memory.png"
check "dpba_memory.sh's table has the central run and L = 3, 5" python3 - "$work/memory/memory.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert [int(r["clusters"]) for r in rows] == [1, 3, 5], rows
assert [int(r["workers"]) for r in rows] == [0, 3, 5], rows
for r in rows[1:]:
    for key in ("worker_mean_over_central", "master_over_central", "iteration_over_central"):
        assert 0.0 < float(r[key]) < 10.0, (key, r)
    assert float(r["worker_mean_observations"]) > 0, r
# GNU time's check on the L = 5 run: the process's own peak RSS agrees.
assert rows[2]["gnu_time_max_rel_diff"] != "" and float(rows[2]["gnu_time_max_rel_diff"]) < 0.05, rows[2]
PY

timeout 600 "$root/bench/dpba_convergence.sh" "$work/map" "$work/convergence" 2 >"$work/convergence.out" 2>&1
check "dpba_convergence.sh exits 0 (got $?; $(tail -n 3 "$work/convergence.out" | tr '\n' ' '))" test $? -eq 0
check "dpba_convergence.sh writes convergence.png" test -s "$work/convergence/convergence.png"
check "dpba_convergence.sh's table has pba and every variant" python3 - "$work/convergence/convergence.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert [r["variant"] for r in rows] == ["pba", "default", "paper", "no_multipliers", "no_refit",
                                        "two_steps", "nogauge", "beta1.1", "L3", "L10"], rows
for r in rows[1:]:
    assert int(r["outer_iterations"]) == 2, r
    assert 0.5 < float(r["global_cost_over_pba"]) < 5.0, r
    assert 0.0 < float(r["ate_over_pgo"]) < 10.0, r
    assert 0.0 < float(r["time_to_solution_over_pba_cpu"]) < 100.0, r
    assert float(r["successful_steps_per_outer"]) > 0, r
PY

finish_checks dpba_bench_scripts_test
