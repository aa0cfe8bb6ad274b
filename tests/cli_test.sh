#!/usr/bin/env bash
# The command line's flag handling and exit codes: `groundcal VERB --help` lists the verb's own
# flags with their defaults (the options structs' defaults) and exits 0; flags take dashes or
# underscores, --noBOOL, --NAME=VALUE and --NAME VALUE; bad usage (unknown verb or flag, a flag
# of another verb, a missing or malformed value, a stray argument) exits 2 with a message that
# names it; every verb's example runs as written; --free-intrinsics with an empty name, `--out -`
# (but track's), a file name that is not UTF-8 are refused; a loop of symbolic links says so;
# messages start with "groundcal VERB:", --log and --v (every verb's) give glog's prefix;
# evaluate prints its tables and CSV, exit 1 when the result has failed frames.
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
# run NAME ARGS...: stdout in $work/NAME.out, stderr in $work/NAME.err, exit code in $code.
run() {
  local name=$1; shift
  set +e
  "$cli" "$@" >"$work/$name.out" 2>"$work/$name.err"
  code=$?
  set -e
}

run usage
check "no verb: exit 2, usage on stderr" '[ $code -eq 2 ] && grep -q "^Usage:" "$work/usage.err"'
run help --help
check "--help: exit 0, every verb" '[ $code -eq 0 ] && [ $(grep -c "^  groundcal " "$work/help.out") -eq 13 ]'
run verb frobnicate
check "unknown verb: exit 2" '[ $code -eq 2 ] && grep -q "unknown verb .frobnicate." "$work/verb.err"'

for verb in simulate solve refine compare evaluate render detect calibrate overlay bev report track export; do
  for h in --help -h --helpfull; do
    run "help_$verb" "$verb" $h
    check "$verb $h: exit 0, usage and example" \
      '[ $code -eq 0 ] && grep -q "^Usage: groundcal $verb " "$work/help_$verb.out" && grep -q "^Example: groundcal $verb " "$work/help_$verb.out"'
  done
  check "$verb: --log and --v listed" \
    'grep -qx -- "  --log" "$work/help_$verb.out" && grep -qx -- "  --v=int32" "$work/help_$verb.out"'
done
# Each verb's example (its --help's "Example:") runs as written from the repository's root, in the
# order of the usage (an example may read what an earlier one wrote); the photographs' verbs
# need opencv-doc.
mkdir "$work/root"
src_dir=$(cd "$src" && pwd)
ln -s "$src_dir/datasets" "$work/root/datasets"
ln -s "$src_dir/tests" "$work/root/tests"
mkdir "$work/bin"  # `groundcal` on the PATH, as the examples call it
ln -s "$(cd "$(dirname "$cli")" && pwd)/$(basename "$cli")" "$work/bin/groundcal"
for verb in simulate solve refine compare evaluate render detect calibrate overlay bev report track export; do
  example=$(sed -n 's/^Example: //p' "$work/help_$verb.out")
  if [[ "$example" == *opencv-doc* || "$example" == *left-calibration* ]] &&
    [ ! -f /usr/share/doc/opencv-doc/examples/data/left01.jpg ]; then
    echo "note: no opencv-doc photographs: $verb's example not run"
    continue
  fi
  set +e
  (cd "$work/root" && PATH="$work/bin:$PATH" && eval "$example" >/dev/null 2>"$work/example.err")
  code=$?
  set -e
  check "$verb's example runs as written: exit $code ($(tail -1 "$work/example.err"))" '[ $code -eq 0 ]'
done

# Each verb's own flags, with dashes, types and the defaults of the options structs.
help_has() { grep -qxF -- "$2" "$work/help_$1.out"; }
check "solve: --multi-set=VALUE" 'help_has solve "  --multi-set=VALUE"'
check "solve: --situation default auto" 'grep -q "(default: auto)" "$work/help_solve.out"'
check "solve: --outlier-threshold default 2" 'grep -A1 -- "--outlier-threshold=double" "$work/help_solve.out" | grep -q "(default: 2)$"'
check "solve: no refine flags" '! grep -q -- "--loss" "$work/help_solve.out"'
check "refine: 18 flags, and --log and --v" '[ $(grep -c "^  --" "$work/help_refine.out") -eq 20 ]'
check "refine: --loss-scale default 1" 'grep -A1 -- "--loss-scale=double" "$work/help_refine.out" | grep -q "(default: 1)$"'
check "refine: --model default per_frame" 'grep -A1 -- "--model=VALUE" "$work/help_refine.out" | grep -q "(default: per_frame)$"'
check "refine: --heading-sigma default none" 'grep -A1 -- "--heading-sigma=VALUE" "$work/help_refine.out" | grep -q "(default: none)$"'
check "refine: --max-iterations default 100" 'grep -A1 -- "--max-iterations=int32" "$work/help_refine.out" | grep -q "(default: 100)$"'
check "refine: --covariance default true" 'grep -A1 -- "--covariance$" "$work/help_refine.out" | grep -q "(default: true)$"'
check "refine: --temporal-sigma without a default" 'grep -A1 -- "--temporal-sigma=VALUE" "$work/help_refine.out" | tail -1 | grep -vq "default"'
check "compare: the refine and ground flags too" 'help_has compare "  --methods=VALUE" && help_has compare "  --ground-near=double" && help_has compare "  --linear-solver=VALUE"'
check "detect: --every default 1, --debug-dir, --quiet" 'grep -A1 -- "--every=int32" "$work/help_detect.out" | grep -q "(default: 1)$" && help_has detect "  --debug-dir=VALUE" && help_has detect "  --quiet"'
check "evaluate: --ground-far default 20" 'grep -A1 -- "--ground-far=double" "$work/help_evaluate.out" | grep -q "(default: 20)$"'

# Bad usage: exit 2 and the message names the problem.
bad() {  # $1: what the message must contain, then the arguments
  local what=$1; shift
  run bad "$@"
  check "$* -> exit 2 naming '$what' (got $code: $(head -1 "$work/bad.err"))" \
    '[ $code -eq 2 ] && grep -qF -- "$what" "$work/bad.err"'
}
bad "unknown flag --bogus" solve --dataset d --out r --bogus
bad "unknown flag --model" solve --dataset d --out r --model mount
bad "unknown flag --nodataset" solve --nodataset
bad "--dataset needs a value" solve --dataset
bad "unexpected argument 'x'" solve x
bad "unexpected argument '-dataset'" solve -dataset d
bad "unexpected argument 'false'" solve --reject-outliers false
bad "--threads: '1.5' is not a valid int32" refine --threads=1.5
bad "--loss_scale: 'abc' is not a valid double" refine --loss-scale abc
bad "--reject_outliers: 'maybe' is not a valid bool" solve --reject-outliers=maybe
bad "--dataset is required" solve --out r
bad "--temporal_sigma: give five numbers" refine --dataset d --out r --temporal-sigma 1,2
bad "--ground_near and --ground_far" evaluate --dataset d --result r --ground-near 5 --ground-far 3
bad "situation: 'z' is not one of auto, a, b, c, d, e" solve --dataset d --out r --situation z
bad "--free_intrinsics: ',' has an empty name" refine --dataset d --out r --free-intrinsics=,
bad "--free_intrinsics: 'fx,' has an empty name" refine --dataset d --out r --free-intrinsics fx,
# `--out -` is the standard output where a verb says so (track), else refused: never a file "-".
cli_path=$(cd "$(dirname "$cli")" && pwd)/$(basename "$cli")
for verb in solve refine compare; do
  set +e
  (cd "$work" && "$cli_path" "$verb" --dataset d --out - >"$work/dash.out" 2>"$work/dash.err")
  code=$?
  set -e
  check "$verb --out -: exit 2, refused, no file '-'" \
    '[ $code -eq 2 ] && grep -qF -- "--out -: $verb writes to a path, not to '"'"'-'"'"'" "$work/dash.err" && [ ! -e "$work/-" ]'
done
bad "--debug_dir -: detect writes to a path" detect --images a.png --camera c --target t --out d --debug-dir -

# Dashes and underscores, both value forms, --noBOOL: the same result.
"$cli" simulate --scenario "$src/datasets/scenarios/floor_grid.json" --out "$work/grid.json" 2>/dev/null
solve() { local out=$1; shift; run solve solve --dataset "$work/grid.json" --out "$work/$out" "$@"; }
solve a.json --multi-set best --reject-outliers --outlier-threshold 3
check "dashes: exit 0" '[ $code -eq 0 ]'
solve b.json --multi_set=best --reject_outliers=true --outlier_threshold=3
check "underscores and =: exit 0" '[ $code -eq 0 ]'
solve c.json --multi-set all
solve d.json --multi-set=best --reject-outliers --noreject-outliers --no-reject_outliers --reject-outliers --outlier-threshold 3
same() { cmp -s <(grep -v '"seconds"' "$work/$1") <(grep -v '"seconds"' "$work/$2"); }
check "dashes and underscores give the same result" 'same a.json b.json'
check "the flags act (best differs from all)" '! same a.json c.json'
check "--noBOOL and --no-BOOL, the last one counts" 'same a.json d.json'

# Messages for a person start with "groundcal VERB:" (a warning's with "warning:"); --log and --v
# give glog's prefix (severity, date, time, thread, file:line); --v is every verb's.
run plain solve --dataset "$work/grid.json" --out "$work/p.json"
check "a message without glog's prefix" 'grep -q "^groundcal solve: solved 20 of 20 frames" "$work/plain.err"'
run logged solve --dataset "$work/grid.json" --out "$work/p.json" --log
check "--log: glog's prefix" 'grep -Eq "^I[0-9]{8} [0-9:.]{15} +[0-9]+ solve.cc:[0-9]+\] solved 20 of 20" "$work/logged.err"'
run verbose refine --dataset "$work/grid.json" --out "$work/p.json" --v=1
check "--v=1: Ceres' report, with glog's prefix" 'grep -q "Solver Summary" "$work/verbose.err" && grep -Eq "^I[0-9]{8} .*refine.cc:[0-9]+\] refined" "$work/verbose.err"'
set +e
echo "not json" | "$cli" track --stdin --dataset-header "$work/grid.json" >/dev/null 2>"$work/warned.err"
set -e
check "a warning says so" 'grep -q "^groundcal track: warning: <stdin>:1: " "$work/warned.err"'

# File names: one that is not UTF-8 is refused up front, named (the result records it as a JSON
# string: it failed at the end, "invalid UTF-8 byte", naming nothing); UTF-8 ones are fine. A
# loop of symbolic links says so (detect's images said "no such file or directory").
cp "$work/grid.json" "$work/b"$'\xff'".json"
run latin solve --dataset "$work/b"$'\xff'".json" --out "$work/latin.json"
check "a dataset named with a byte that is not UTF-8: exit 2, named, nothing written" \
  '[ $code -eq 2 ] && grep -qF -- "--dataset '"'$work/b\\xFF.json'"': the name is not UTF-8" "$work/latin.err" && [ ! -e "$work/latin.json" ]'
run latin_out solve --dataset "$work/grid.json" --out "$work/r"$'\xfe'".json"
check "an output named so: exit 2" '[ $code -eq 2 ] && grep -qF -- "--out" "$work/latin_out.err" && [ ! -e "$work/r"$'"'\\xfe'"'".json" ]'
run utf8 solve --dataset "$work/grid.json" --out "$work/"$'\xc3\xa9t\xc3\xa9'".json"
check "a UTF-8 name (été.json): written" '[ $code -eq 0 ] && [ -s "$work/"$'"'\\xc3\\xa9t\\xc3\\xa9'"'".json" ]'
ln -s loop_b "$work/loop_a"
ln -s loop_a "$work/loop_b"
bad "loop_a: Too many levels of symbolic links (a loop of symbolic links?)" detect --images "$work/loop_a" \
  --camera "$src/tests/data/cameras/left-camera.json" --target "$src/tests/data/targets/opencv-left-chessboard.json" --out "$work/d.json"
bad "loop_a: cannot open the dataset: Too many levels of symbolic links" solve --dataset "$work/loop_a" --out "$work/r.json"

# evaluate: the error table, the poses, the CSV; exit 1 when the result has failed frames.
run eval evaluate --dataset "$work/grid.json" --result "$work/a.json"
check "evaluate: exit 0 and the tables" \
  '[ $code -eq 0 ] && grep -q "^Errors against truth" "$work/eval.out" && grep -q "^Summary over 20 solved frames of 20 (0 failed)" "$work/eval.out" && grep -q "^closed_form    ground@far " "$work/eval.out"'
run poses evaluate --dataset "$work/grid.json" --result "$work/a.json" --poses
check "evaluate --poses: estimate / truth" \
  '[ $code -eq 0 ] && grep -q "^Estimates next to the truth" "$work/poses.out" && grep -Eq "^000000 +closed_form +-?[0-9.]+ / -?[0-9.]+" "$work/poses.out"'
run csv evaluate --dataset "$work/grid.json" --result "$work/a.json" --csv
check "evaluate --csv: header and 20 rows" \
  '[ "$(head -1 "$work/csv.out")" = "id,method,status,yaw_deg,pitch_deg,roll_deg,height_m,lateral_m,ground_rms_m,ground_far_m" ] && [ $(grep -c ",closed_form,ok," "$work/csv.out") -eq 20 ]'
python3 - "$work/a.json" "$work/failed.json" <<'PY' 2>/dev/null || true
import json, sys
r = json.load(open(sys.argv[1]))
f = r["frames"][0]
r["frames"][0] = {"id": f["id"], "status": "error", "error": "made to fail"}
r["summary"]["ok"] -= 1
r["summary"]["failed"] += 1
json.dump(r, open(sys.argv[2], "w"), indent=1)
PY
if [ -s "$work/failed.json" ]; then
  run failed evaluate --dataset "$work/grid.json" --result "$work/failed.json" --csv
  check "evaluate: exit 1 with a failed frame, its row empty" \
    '[ $code -eq 1 ] && grep -q "^000000,closed_form,error,,,,,,,$" "$work/failed.out"'
  run failed_table evaluate --dataset "$work/grid.json" --result "$work/failed.json"
  check "evaluate: a failed frame is not solved" \
    '[ $code -eq 1 ] && grep -q "^000000    closed_form    (not solved)$" "$work/failed_table.out"'
else
  echo "note: no python3, the failed-frame evaluation not checked"
fi

finish cli
