#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/install_deps.sh"
"$root/deploy/build.sh"
source "$root/deploy/mpi_env.sh"
cd "$root/build"
ctest --output-on-failure -j "$(nproc)" --timeout 600
