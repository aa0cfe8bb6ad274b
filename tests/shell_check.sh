# Sourced by the shell tests: a scratch folder $work (removed on exit), the counters, and
#   check DESCRIPTION CONDITION   counts CONDITION (eval'd) as passed or failed
#   finish NAME                   prints "NAME: N passed, M failed", fails when M > 0
#   run NAME ARGS...              runs $cli ARGS: stdout in $work/NAME.out, stderr in
#                                 $work/NAME.err, the exit code in $code
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
check() {
  if eval "$2"; then passed=$((passed + 1)); else echo "FAILED: $1"; failed=$((failed + 1)); fi
}
finish() {
  echo "$1: $passed passed, $failed failed"
  [ "$failed" -eq 0 ]
}
run() {
  local name=$1; shift
  set +e
  "$cli" "$@" >"$work/$name.out" 2>"$work/$name.err"
  code=$?
  set -e
}
