#!/usr/bin/env bash
# Builds dpba with AddressSanitizer and UndefinedBehaviorSanitizer
# (-DDPBA_SANITIZE=ON, Release) into ./build-sanitize and runs the test
# suite under them, except what does not fit CI's time or does not hold
# under the sanitizers: the tests on the real EuRoC and TUM sequences and
# the other runs over 10 s (the pyramid, pipeline-solver, end-to-end and
# benchmark-script tests), the tests that start mpirun (Open MPI's own
# allocations are not instrumented) and the RSS tests (Memory.*: ASan keeps
# freed memory in quarantine). The master and the workers still run
# under the sanitizers in one process (dpba_loop_test).
# Usage: deploy/sanitize_tests.sh [JOBS]. Exit status: ctest's.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
jobs=${1:-$(nproc)}
build=$root/build-sanitize
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDPBA_SANITIZE=ON
cmake --build "$build" -j "$jobs"
source "$root/deploy/mpi_env.sh"
# Leaks are reported too; a report fails the test.
export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
excluded='Euroc|Tum|DpbaImport|LoopClosure|^pyramid$|PipelineSolvers|dpba_master_end_to_end'
excluded+='|dpba_bench_scripts|dpba_faults|chunked_transfer|bench_cli|dpba_plot|^Memory\.'
cd "$build"
ctest --output-on-failure -j "$jobs" --timeout 900 -E "$excluded"
