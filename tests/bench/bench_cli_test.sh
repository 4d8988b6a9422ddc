#!/usr/bin/env bash
# The benchmark programs' command lines: --help exits 0 and lists the
# options, an unknown option exits 2 naming it. No benchmark is run.
# Usage: bench_cli_test.sh BIN_DIR
set -uo pipefail
bin=$1

failures=0
check() {  # check NAME CONDITION...
  local name=$1
  shift
  if ! "$@"; then
    echo "FAIL: $name" >&2
    failures=$((failures + 1))
  fi
}

# check_cli PROGRAM OPTION...: the options its --help must list.
check_cli() {
  local program=$1
  shift
  local output code
  output=$("$bin/$program" --help 2>&1)
  code=$?
  check "$program --help exits 0 (got $code)" test "$code" -eq 0
  for option in "$@"; do
    check "$program --help lists $option" grep -q -- "$option" <<<"$output"
  done
  output=$("$bin/$program" --no-such-option 2>&1)
  code=$?
  check "$program --no-such-option exits 2 (got $code)" test "$code" -eq 2
  check "$program names --no-such-option" grep -q -- "--no-such-option" <<<"$output"
}

check_cli dpba_bench_pba --preset --seed --map --iterations \
  --autodiff_observations --threads --linear_solver --sparse_library \
  --interpolation
check_cli dpba_bench_residual --observations --lm_observations --repeats --seed
check_cli dpba_bench_clusters --map --clusters --seed --format

if [ "$failures" -gt 0 ]; then
  echo "bench_cli_test: $failures failure(s)" >&2
  exit 1
fi
echo "bench_cli_test: all checks passed"
