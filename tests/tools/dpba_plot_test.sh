#!/usr/bin/env bash
# Test of tools/dpba_plot.py on a small synthetic run output.
# Usage: dpba_plot_test.sh TOOLS_DIR WORK_DIR
#   TOOLS_DIR  the directory holding dpba_plot.py
#   WORK_DIR   a scratch directory (the test uses WORK_DIR/dpba_plot_test)
# The interpreter is $PYTHON if set, else the first of python3 and
# /usr/bin/python3 (Debian's, with python3-matplotlib) that has matplotlib.
set -euo pipefail

if [[ $# -ne 2 ]]; then
  echo "usage: $0 TOOLS_DIR WORK_DIR" >&2
  exit 2
fi
PLOT="$1/dpba_plot.py"
WORK="$2/dpba_plot_test"

fail() {
  echo "dpba_plot_test: FAILED: $*" >&2
  exit 1
}

if [[ -n "${PYTHON:-}" ]]; then candidates=("$PYTHON"); else candidates=(python3 /usr/bin/python3); fi
PY=""
for candidate in "${candidates[@]}"; do
  if "$candidate" -c 'import matplotlib, numpy' 2>/dev/null; then
    PY="$candidate"
    break
  fi
done
[[ -n "$PY" ]] || fail "no python3 with matplotlib and numpy (install python3-matplotlib)"
[[ -f "$PLOT" ]] || fail "$PLOT does not exist"

rm -rf "$WORK"
RUN="$WORK/run"
mkdir -p "$RUN/map"

# Per-axis noise bound (m) of the pba estimate, in ground-truth units.
NOISE=0.002

# Ground truth: a 2 m circle with a vertical wiggle, 10 Hz. Estimates: the
# ground truth plus bounded noise, then scaled, rotated and shifted; their
# stamps are 3 ms late (still within the 0.01 s association window).
"$PY" - "$RUN" "$NOISE" <<'EOF'
import sys
import numpy as np

run, noise = sys.argv[1], float(sys.argv[2])
rng = np.random.default_rng(7)
n = 80
stamps = 100.0 + 0.1 * np.arange(n)
theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
gt = np.stack([2.0 * np.cos(theta), 2.0 * np.sin(theta), 0.2 * np.sin(2 * theta)], axis=1)

def write(path, stamps, positions):
    with open(path, "w") as f:
        f.write("# timestamp tx ty tz qx qy qz qw\n")
        for t, p in zip(stamps, positions):
            f.write("%.6f %.9f %.9f %.9f 0 0 0 1\n" % (t, *p))

a = 0.7
rotation = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
def transformed(bound):
    noisy = gt + rng.uniform(-bound, bound, gt.shape)
    return 0.4 * noisy @ rotation.T + np.array([5.0, -3.0, 1.0])

write(run + "/map/groundtruth.tum", stamps, gt)
write(run + "/trajectory_init.tum", stamps + 0.003, transformed(0.05))
write(run + "/trajectory_pba.tum", stamps + 0.003, transformed(noise))
with open(run + "/convergence.csv", "w") as f:
    f.write("stage,iteration,wall_time_s,global_cost,local_cost,rho,ate,cpu_time_s,"
            "local_iterations,successful_local_steps,clusters_without_step,"
            "consensus_rotation,consensus_translation_m\n")
    for i in range(6):
        cost = 1e6 * 0.3 ** i + 100.0
        f.write("pba,%d,%.3f,%.6g,%.6g,,%.6g,%.3f,,,,,\n" % (i, 0.5 * i, cost, cost, 0.03 * 0.5 ** i + noise, 0.4 * i))
    for i in range(1, 4):
        cost = 1.1e6 * 0.3 ** i + 100.0
        f.write("dpba,%d,%.3f,%.6g,%.6g,%.6g,%.6g,%.3f,%d,%d,%d,%.6g,%.6g\n" % (
            i, 0.6 * i, cost, 0.9 * cost, 1e5 * 1.06 ** i, 0.03 * 0.5 ** i + noise, 0.2 * i,
            12 - i, 5, i - 1, 1e-3 / i, 2e-3 / i))
EOF

# A successful run writes both plots.
rc=0
out=$("$PY" "$PLOT" "$RUN" --print-ate 2>"$WORK/stderr") || rc=$?
[[ $rc -eq 0 ]] || fail "plot run exited $rc: $(cat "$WORK/stderr")"
for name in convergence trajectory; do
  png="$RUN/$name.png"
  [[ -f "$png" ]] || fail "$png was not written"
  grep -qxF "wrote $png" <<<"$out" || fail "no 'wrote $png' line in: $out"
  signature=$(head -c 8 "$png" | od -An -tx1 | tr -d ' \n')
  [[ "$signature" == "89504e470d0a1a0a" ]] || fail "$png lacks the PNG signature ($signature)"
  "$PY" -c '
import sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.image as mpimg
h, w = mpimg.imread(sys.argv[1]).shape[:2]
sys.exit(0 if h > 200 and w > 200 else "%s: %dx%d px" % (sys.argv[1], w, h))
' "$png" || fail "$png is too small"
done

# The Sim(3)-aligned noisy copy has a small ATE, the init one a larger one.
pba_ate=$(awk '$1 == "pba" {print $2}' <<<"$out")
init_ate=$(awk '$1 == "init" {print $2}' <<<"$out")
[[ -n "$pba_ate" && -n "$init_ate" ]] || fail "--print-ate lacks pba or init: $out"
awk -v a="$pba_ate" -v b="$NOISE" 'BEGIN {exit !(a < 3 * b)}' ||
  fail "pba ATE $pba_ate m is not below 3 x $NOISE m"
awk -v a="$pba_ate" -v b="$init_ate" 'BEGIN {exit !(a < b)}' ||
  fail "pba ATE $pba_ate m is not below the init ATE $init_ate m"

# --help lists every argument.
help=$("$PY" "$PLOT" --help) || fail "--help exited nonzero"
for arg in OUTPUT_DIR --groundtruth --out --format --print-ate; do
  grep -qF -- "$arg" <<<"$help" || fail "--help does not mention $arg"
done

# --out writes elsewhere; without convergence.csv only the trajectory plot.
mkdir -p "$WORK/nocsv"
cp "$RUN"/trajectory_*.tum "$WORK/nocsv/"
rc=0
"$PY" "$PLOT" "$WORK/nocsv" --groundtruth "$RUN/map/groundtruth.tum" --out "$WORK/nocsv_plots" \
  >"$WORK/stdout" 2>"$WORK/stderr" || rc=$?
[[ $rc -eq 0 ]] || fail "run without convergence.csv exited $rc: $(cat "$WORK/stderr")"
[[ -f "$WORK/nocsv_plots/trajectory.png" ]] || fail "--out did not receive trajectory.png"
[[ ! -e "$WORK/nocsv_plots/convergence.png" ]] || fail "convergence.png written without convergence.csv"
grep -q "convergence" "$WORK/stderr" || fail "the skipped convergence plot is not reported"

# A non-numeric cost on line 4 is an input error naming the file and line.
mkdir -p "$WORK/bad"
cp -r "$RUN"/. "$WORK/bad/"
sed -i '4s/^pba,2,\([^,]*\),[^,]*,/pba,2,\1,abc,/' "$WORK/bad/convergence.csv"
grep -q '^pba,2,[^,]*,abc,' "$WORK/bad/convergence.csv" || fail "could not corrupt the test csv"
rc=0
"$PY" "$PLOT" "$WORK/bad" >"$WORK/stdout" 2>"$WORK/stderr" || rc=$?
[[ $rc -eq 1 ]] || fail "malformed convergence.csv exited $rc, expected 1"
grep -qF "$WORK/bad/convergence.csv:4:" "$WORK/stderr" ||
  fail "the error does not name convergence.csv line 4: $(cat "$WORK/stderr")"

# A missing OUTPUT_DIR is an input error; a bad option a usage error.
rc=0
"$PY" "$PLOT" "$WORK/does_not_exist" >"$WORK/stdout" 2>"$WORK/stderr" || rc=$?
[[ $rc -eq 1 ]] || fail "missing OUTPUT_DIR exited $rc, expected 1"
rc=0
"$PY" "$PLOT" "$RUN" --no-such-option >"$WORK/stdout" 2>"$WORK/stderr" || rc=$?
[[ $rc -eq 2 ]] || fail "an unknown option exited $rc, expected 2"

echo "dpba_plot_test: ok"
