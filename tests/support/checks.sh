# The assertions of the shell tests, sourced by them: `check NAME
# CONDITION...` runs the condition and counts it as passed or failed
# (printing "FAIL: NAME"), `contains FILE TEXT` greps for fixed text
# (`not_contains FILE TEXT` for its absence), and
# `finish_checks NAME` prints the counts and returns nonzero on a failure.
failures=0
passes=0
check() {
  local name=$1
  shift
  if "$@"; then
    passes=$((passes + 1))
  else
    echo "FAIL: $name" >&2
    failures=$((failures + 1))
  fi
}
contains() { grep -q -- "$2" "$1"; }
not_contains() { ! grep -q -- "$2" "$1"; }
finish_checks() {
  echo "$1: $passes passed, $failures failed"
  [ "$failures" -eq 0 ]
}
