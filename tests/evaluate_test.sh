#!/usr/bin/env bash
# groundcal evaluate (issue #26): a result with a frame the dataset lacks is evaluated on the
# others, the frame named and left out (exit as the result's own frames say); a result none of
# whose frames are in the dataset is refused (exit 2) saying so; the ground error of estimates
# without X (one line set direction) leaves X out, and the output says so.
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
d=$src/datasets/examples/paper_track.json  # one line set along X: X is not observed
"$cli" solve --dataset "$d" --out "$work/r.json" 2>/dev/null
frames=$(/usr/bin/python3 -c 'import json, sys; print(len(json.load(open(sys.argv[1]))["frames"]))' "$d")

run plain evaluate --dataset "$d" --result "$work/r.json"
check "evaluate: exit 0 ($code)" '[ $code -eq 0 ]'
check "the ground error leaves X out, and says so" \
  'grep -qF "X: $frames solved frames have no X of their own (line sets in one direction do not observe it; the mount model has none): their ground error takes the truth'"'"'s X, so it leaves X out." "$work/plain.out"'

# One frame more than the dataset has, and one with an id of no frame of it.
/usr/bin/python3 - "$work/r.json" "$work/extra.json" "$work/other.json" <<'PY'
import copy, json, sys
r = json.load(open(sys.argv[1]))
extra = copy.deepcopy(r)
frame = copy.deepcopy(next(f for f in r["frames"] if f["status"] == "ok"))
frame["id"] = "not-in-the-dataset"
extra["frames"].append(frame)
extra["summary"]["frames"] += 1
extra["summary"]["ok"] += 1
json.dump(extra, open(sys.argv[2], "w"))
other = copy.deepcopy(r)
for k, f in enumerate(other["frames"]):
    f["id"] = "elsewhere-%d" % k
json.dump(other, open(sys.argv[3], "w"))
PY
run extra evaluate --dataset "$d" --result "$work/extra.json"
check "a frame the dataset lacks: exit 0, the others evaluated ($code)" \
  '[ $code -eq 0 ] && grep -q "^Summary over $((frames + 1)) solved frames of $((frames + 1)) (0 failed, 1 not in the dataset: \"not-in-the-dataset\")$" "$work/extra.out"'
check "... and a warning names it" \
  'grep -qF "1 of its $((frames + 1)) frames are not in $d (\"not-in-the-dataset\"): left out of the evaluation" "$work/extra.err"'
check "... its rows are the others'" \
  'cmp -s <(grep -v "^Summary" "$work/extra.out") <(grep -v "^Summary" "$work/plain.out")'
run extra_csv evaluate --dataset "$d" --result "$work/extra.json" --csv
check "--csv: a row per frame of the dataset, none for the other ($code)" \
  '[ $code -eq 0 ] && [ $(grep -c ",closed_form,ok," "$work/extra_csv.out") -eq $frames ] && ! grep -q "^not-in-the-dataset," "$work/extra_csv.out"'
run other evaluate --dataset "$d" --result "$work/other.json"
check "no frame in the dataset: exit 2, saying so ($code)" \
  '[ $code -eq 2 ] && grep -qF "no frame of the result has a truth pose to compare with ($frames of its $frames frames are not in the dataset: \"elsewhere-0\", \"elsewhere-1\"" "$work/other.err" && grep -qF "a result of another dataset?)" "$work/other.err"'
finish evaluate_test
