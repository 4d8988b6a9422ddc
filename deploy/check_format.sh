#!/usr/bin/env bash
# Checks every C++ source against clang-format and the checked-in
# .clang-format; exits 1 and lists the files that differ.
# Usage: deploy/check_format.sh [--fix]   (--fix rewrites them in place)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
command -v clang-format >/dev/null || {
  echo "check_format: clang-format is missing (deploy/install_deps.sh installs it)" >&2
  exit 1
}
mapfile -t files < <(git ls-files --cached --others --exclude-standard '*.cc' '*.h')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
differ=()
for file in "${files[@]}"; do
  clang-format --dry-run --Werror "$file" >/dev/null 2>&1 || differ+=("$file")
done
if [ ${#differ[@]} -gt 0 ]; then
  echo "check_format: ${#differ[@]} file(s) differ from clang-format; run deploy/check_format.sh --fix:" >&2
  printf '  %s\n' "${differ[@]}" >&2
  exit 1
fi
echo "check_format: ${#files[@]} files formatted"
