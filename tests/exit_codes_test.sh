#!/usr/bin/env bash
# Every verb's exit codes (README, "Exit codes"; detect's and render's other cases are in
# detect_cli_test.sh and render_cli_test.sh): 0 success; 1 a run whose frames partly failed
# (or, in compare, a method that cannot run on the dataset: left out with a note); 2 usage or
# input errors: a flag value that does not parse, an unknown flag, a missing file, a malformed
# file, an output that is one of the inputs (by identity: `./`, symbolic and hard links, `>>`);
# 3 an internal error (here: out of memory under a memory limit, where `groundcal simulate` used
# to end in std::terminate and exit 134). A refused or failed run writes nothing: the output
# keeps what it held. `solve` and `refine` agree (1) on a dataset where no frame can be solved.
#
# Internal errors of the other verbs: they run under the same guard (tools/groundcal/guard.h),
# which tests/cli_guard_test.cc makes throw std::out_of_range for every verb's name. Under a
# memory limit, a dataset verb runs out of memory in the JSON reader, where nlohmann::json's
# destructor itself allocates and calls std::terminate (exit 134): a limit of the reader's DOM,
# reported to its owner, so not checked here.
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$(realpath "$1")
src=$(realpath "$2")
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
cd "$work"
# run NAME ARGS...: stdout in NAME.out, stderr in NAME.err, exit code in $code.
run() {
  local name=$1; shift
  set +e
  "$cli" "$@" >"$name.out" 2>"$name.err"
  code=$?
  set -e
}
# expect CODE WHAT NAME ARGS...: runs, and checks the exit code and that stderr contains WHAT.
expect() {
  local want=$1 what=$2 name=$3; shift 3
  run "$name" "$@"
  check "$name: exit $want (got $code: $(grep -v '^[IW][0-9]' "$name.err" | head -1))" \
    '[ $code -eq $want ] && { [ -z "$what" ] || grep -qF -- "$what" "$name.err"; }'
}
# unchanged FILE: FILE is byte-identical to FILE.orig.
unchanged() { cmp -s "$1" "$1.orig"; }

# Inputs: the paper's track (truth, a checkerboard, ground markers), 50 frames; the same with
# frame 0's lines made to coincide (that frame fails), with every frame so (no frame can be
# solved), and with its checkerboard's corners on one row (opencv_static cannot run).
cp "$src/datasets/scenarios/paper_track.json" s.json
expect 0 "" simulate_ok simulate --scenario s.json --out d.json
python3 - <<'PY'
import json
d = json.load(open("d.json"))
def coincide(frame):
    for line in frame["lines"][1:]:
        line["points"] = [list(p) for p in frame["lines"][0]["points"]]
part = json.loads(json.dumps(d)); coincide(part["frames"][0])
json.dump(part, open("part.json", "w"))
every = json.loads(json.dumps(d))
for f in every["frames"]: coincide(f)
json.dump(every, open("every.json", "w"))
board = json.loads(json.dumps(d))
for view in board["checkerboard"]["views"]:
    view["corners"] = [[100.0 + 0.001 * i, 100.0] for i in range(len(view["corners"]))]
json.dump(board, open("board.json", "w"))
nocb = json.loads(json.dumps(d)); del nocb["checkerboard"]
json.dump(nocb, open("nocb.json", "w"))
notruth = json.loads(json.dumps(d))
for f in notruth["frames"]: f.pop("truth", None)
json.dump(notruth, open("notruth.json", "w"))
PY
head -c 2000 d.json >truncated.json
head -c 300 s.json >truncated_scenario.json
for f in d s part; do cp "$f.json" "$f.json.orig"; done
check "simulate: the dataset written" '[ -s d.json ] && grep -q "\"frames\"" d.json'

# --- success ---------------------------------------------------------------------------------
expect 0 "" solve_ok solve --dataset d.json --out r.json
expect 0 "" refine_ok refine --dataset d.json --out rr.json
expect 0 "" compare_ok compare --dataset d.json --out cmp
expect 0 "" evaluate_ok evaluate --dataset d.json --result r.json

# --- partly failed frames (simulate has none) --------------------------------------------------
expect 1 "frame 000000" solve_part solve --dataset part.json --out rp.json
check "solve, partly failed: the result written, 49 of 50" 'grep -q "\"ok\": 49" rp.json'
expect 1 "frame 000000" refine_part refine --dataset part.json --out rrp.json
check "refine, partly failed: the result written" 'grep -q "\"failed\": 1" rrp.json'
expect 1 "" compare_part compare --dataset part.json --out cmp_part
check "compare, partly failed: every file written" '[ $(ls cmp_part | wc -l) -eq 8 ]'
expect 1 "" evaluate_part evaluate --dataset part.json --result rp.json
# No frame can be solved: solve and refine agree.
expect 1 "" solve_every solve --dataset every.json --out re.json
expect 1 "frame 000000" refine_every refine --dataset every.json --out rre.json
check "refine, no frame solved: a result with 50 failed frames, as solve's" \
  'grep -q "\"failed\": 50" re.json && grep -q "\"failed\": 50" rre.json'
# A method that cannot run on the dataset: left out with a note, the others written, exit 1.
expect 1 "opencv_static: left out" compare_board compare --dataset board.json --out cmp_board
check "compare, opencv_static left out: the note in comparison.md, the other files written" \
  'grep -q "^- opencv_static: left out, it cannot run on this dataset: checkerboard" cmp_board/comparison.md && [ -s cmp_board/refined.json ] && [ ! -e cmp_board/opencv_static.json ]'

expect 1 "no method could run on board.json, nothing written" compare_none compare --dataset board.json --out cmp_none --methods opencv_static
check "compare, no method could run: nothing written" '[ ! -e cmp_none ]'

# --- bad flag value ----------------------------------------------------------------------------
expect 2 "--out is required" simulate_value simulate --scenario s.json --out=
expect 2 "--outlier_threshold: 'abc' is not a valid double" solve_value solve --dataset d.json --out x.json --outlier-threshold abc
expect 2 "--threads: 'x' is not a valid int32" refine_value refine --dataset d.json --out x.json --threads=x
expect 2 "--methods: 'magic'" compare_value compare --dataset d.json --out x_cmp --methods closed_form,magic
expect 2 "--ground_far: 'far' is not a valid double" evaluate_value evaluate --dataset d.json --result r.json --ground-far far
expect 2 "--every: 'x' is not a valid int32" detect_value detect --images d.json --camera d.json --target s.json --out x.json --every=x
expect 2 "--out is required" render_value render --scenario s.json --out=
expect 2 "--every: 'x' is not a valid int32" calibrate_value calibrate --images d.json --camera d.json --target s.json --out x_cal --every=x
check "bad flag values: nothing written" '[ ! -e x.json ] && [ ! -e x_cmp ] && [ ! -e x_cal ]'

# --- unknown flag ------------------------------------------------------------------------------
for verb in simulate solve refine compare evaluate detect render calibrate overlay bev report; do
  expect 2 "unknown flag --bogus" "${verb}_unknown" $verb --bogus
done

# --- missing file ------------------------------------------------------------------------------
expect 2 "missing.json" simulate_missing simulate --scenario missing.json --out x.json
for verb in solve refine compare; do
  expect 2 "missing.json" "${verb}_missing" $verb --dataset missing.json --out x.json
done
expect 2 "missing.json" evaluate_missing evaluate --dataset d.json --result missing.json
check "missing files: nothing written" '[ ! -e x.json ]'

# --- malformed file ----------------------------------------------------------------------------
expect 2 "invalid JSON" simulate_malformed simulate --scenario truncated_scenario.json --out x.json
for verb in solve refine; do
  expect 2 "invalid JSON" "${verb}_malformed" $verb --dataset truncated.json --out x.json
done
expect 2 "invalid JSON" compare_malformed compare --dataset truncated.json --out x_cmp
expect 2 "invalid JSON" evaluate_malformed evaluate --dataset d.json --result truncated.json
check "malformed files: nothing written" '[ ! -e x.json ] && [ ! -e x_cmp ]'

# --- output equal to an input: refused before anything is read or written ----------------------
ln -s d.json link.json
ln d.json hard.json
mkdir -p cmp_link && ln d.json cmp_link/refined.json
same="is the same file as"
expect 2 "$same --scenario s.json" simulate_same simulate --scenario s.json --out ./s.json
expect 2 "$same --dataset d.json" solve_same solve --dataset d.json --out ./d.json
expect 2 "$same --dataset d.json" solve_link solve --dataset d.json --out link.json
expect 2 "$same --dataset hard.json" refine_same refine --dataset hard.json --out d.json
expect 2 "$same --dataset d.json" compare_same compare --dataset d.json --out cmp_link
set +e
"$cli" evaluate --dataset d.json --result r.json >>d.json 2>evaluate_same.err
code=$?
set -e
check "evaluate >> its dataset: exit 2 (got $code)" \
  '[ $code -eq 2 ] && grep -qF "the standard output $same --dataset d.json" evaluate_same.err'
check "output equal to an input: the inputs untouched" 'unchanged d.json && unchanged s.json'
check "compare refused: nothing written into its folder" '[ "$(ls cmp_link)" = refined.json ]'

# --- a failed run writes nothing: the previous result stays ------------------------------------
cp rp.json r_keep.json
cp r_keep.json r_keep.json.orig
expect 2 "invalid JSON" solve_keep solve --dataset truncated.json --out r_keep.json
check "a refused run keeps the previous result" 'unchanged r_keep.json'
# compare refused after some methods ran (it used to leave their result files): the folder as it
# was, the user's file in it kept.
mkdir -p cmp_keep && echo "mine" >cmp_keep/notes.txt
expect 2 "opencv_static needs" compare_keep compare --dataset nocb.json --out cmp_keep --methods closed_form,opencv_static
check "compare refused (a method named that cannot run): the folder as it was" '[ "$(ls -A cmp_keep)" = notes.txt ]'
expect 2 "no frame has a truth pose" compare_truth compare --dataset notruth.json --out cmp_keep
check "compare refused (no truth, after every method ran): the folder as it was" '[ "$(ls -A cmp_keep)" = notes.txt ]'

# --- internal error ----------------------------------------------------------------------------
# A checkerboard of 1000 x 1000 corners in 10 views (allowed; 160 MB of corners) under an
# address-space limit 40 MB above what the program needs: std::bad_alloc, which ended in
# std::terminate (exit 134).
python3 - <<'PY'
import json
s = json.load(open("s.json"))
s["checkerboard"] = {"pattern": [1000, 1000], "square": 0.0001, "views": 10, "sigma_px": 0.1}
json.dump(s, open("huge_board.json", "w"))
PY
# Not under the sanitizers, whose shadow memory does not fit under ulimit -v (the guard's catch
# is tested there by cli_guard_test).
# (The libraries are read first: `ldd | grep -q` fails under pipefail when grep stops early.)
libraries=$(ldd "$cli")
if grep -q 'libasan\|libubsan' <<<"$libraries"; then
  echo "skipped under the sanitizers: simulate out of memory (ulimit -v)"
else
  # The limit: 40 MB above the least address space in which this build simulates the ordinary
  # scenario (the shared libraries alone take 50 to 100 MB, depending on what OpenCV loads).
  base=0
  for limit in $(seq 40000 10000 2000000); do
    if (ulimit -v "$limit" && exec "$cli" simulate --scenario s.json --out base.json) \
      >/dev/null 2>&1; then
      base=$limit
      break
    fi
  done
  rm -f base.json
  check "simulate runs under some address-space limit" "[ $base -gt 0 ]"
  set +e
  (ulimit -v $((base + 40000)) && exec "$cli" simulate --scenario huge_board.json --out big.json) \
    >simulate_internal.out 2>simulate_internal.err
  code=$?
  set -e
  check "simulate out of memory: exit 3, internal error (got $code: $(tail -1 simulate_internal.err))" \
    '[ $code -eq 3 ] && grep -q "^groundcal simulate: internal error: out of memory" simulate_internal.err && [ ! -e big.json ]'
fi

# --- the usage says so -------------------------------------------------------------------------
run usage --help
check "usage: the exit codes" 'grep -q "Exit codes: 0 ok, 1 some frames failed, 2 bad input or usage, 3 internal error" usage.out'

finish exit_codes
