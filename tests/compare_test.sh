#!/usr/bin/env bash
# groundcal compare on the paper's track (it has a checkerboard session and ground markers):
# one result file per method, and the comparison as Markdown and CSV.
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
"$cli" simulate --scenario "$src/datasets/scenarios/paper_track.json" --out "$work/track.json" 2>/dev/null
set +e
"$cli" compare --dataset "$work/track.json" --out "$work/cmp" >"$work/stdout" 2>"$work/stderr"
code=$?
set -e
check "compare exits 0 (got $code: $(tail -2 "$work/stderr"))" '[ $code -eq 0 ]'
for m in closed_form refined opencv_static opencv_pnp_ippe opencv_pnp_iterative opencv_pnp_sqpnp; do
  check "$m.json written" '[ -s "$work/cmp/$m.json" ] && grep -q "\"method\": \"$m\"" "$work/cmp/$m.json"'
  check "$m in the CSV" 'grep -q "^$m,height,m," "$work/cmp/comparison.csv"'
  check "$m in the Markdown" 'grep -q "^| $m | roll |" "$work/cmp/comparison.md"'
done
check "CSV header" '[ "$(head -1 "$work/cmp/comparison.csv")" = "method,parameter,unit,frames,mean,rms,median,p95,max" ]'
check "7 parameters x 6 methods" '[ $(($(wc -l <"$work/cmp/comparison.csv") - 1)) -eq 42 ]'
# An unknown method is bad usage.
set +e
"$cli" compare --dataset "$work/track.json" --out "$work/cmp2" --methods closed_form,magic 2>"$work/err2"
code=$?
set -e
check "unknown method gives exit 2" '[ $code -eq 2 ] && grep -q "magic" "$work/err2"'
finish compare
