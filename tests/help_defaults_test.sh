#!/usr/bin/env bash
# Every verb's --help tells the defaults that verb uses: each verb runs once with its defaults and
# once with every default its --help prints given explicitly (--FLAG=VALUE, the value before a
# "; note"), and the two runs must write the same (files and standard output; the run's seconds,
# latency and command line left out, numbers equal to 1e-6: calibrate refines on every core, whose
# sums differ in the last digits, up to 3e-9 of a sigma on a loaded machine; a wrong default
# changes far more). A default that is a rule, not a value ("without it: ..."),
# cannot be given and is left out. calibrate, detect and the pictures need opencv-doc's photos
# (skipped, saying so, without them).
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
if ! command -v python3 >/dev/null; then
  echo "help_defaults_test needs python3"
  exit 1
fi

# explicit VERB: the printed defaults of VERB's flags as arguments, one per line.
explicit() {
  "$cli" "$1" --help | python3 -c '
import re, sys
text = sys.stdin.read()
for name, rest in re.findall(r"^  --([\w-]+)(?:=\S+)?\n      (.*)$", text, re.M):
    found = re.search(r"\(default: (.*?)(?:; [^;]*)?\)$", rest)
    if found:
        print("--%s=%s" % (name, found.group(1)))'
}

# same A B: files or folders A and B hold the same (see above); says what differs.
same() {
  python3 - "$1" "$2" "$cli" <<'PY'
import os, re, sys
a, b = sys.argv[1], sys.argv[2]
# The run's time, and its command line (in calibration.yaml and the report, with the program).
ignored = re.compile(r'"seconds"|"latency_ms"|' + re.escape(sys.argv[3]))
number = re.compile(r"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")
def lines(path):
    with open(path, "rb") as f:
        data = f.read()
    try:
        text = data.decode()
    except UnicodeDecodeError:
        return None, data
    return [l for l in text.splitlines() if not ignored.search(l)], None
def close(x, y):
    x, y = float(x), float(y)
    return abs(x - y) <= 1e-6 * max(abs(x), abs(y)) + 1e-9
def same_file(p, q):
    (lp, bp), (lq, bq) = lines(p), lines(q)
    if lp is None or lq is None:
        return bp == bq
    if len(lp) != len(lq):
        return False
    for x, y in zip(lp, lq):
        if number.sub("#", x) != number.sub("#", y):
            return False
        if not all(close(u, v) for u, v in zip(number.findall(x), number.findall(y))):
            return False
    return True
def files(root):
    if os.path.isfile(root):
        return {"": root}
    found = {}
    for d, _, names in os.walk(root):
        for n in names:
            if d.endswith("/plots") or n.endswith(".png") and "/calibrate" in root:
                continue  # matplotlib's drawing, calibrate's pictures of refined.json
            found[os.path.relpath(os.path.join(d, n), root)] = os.path.join(d, n)
    return found
fa, fb = files(a), files(b)
if sorted(fa) != sorted(fb):
    print("  not the same files: %s / %s" % (sorted(set(fa) - set(fb)), sorted(set(fb) - set(fa))))
    sys.exit(1)
bad = [n for n in sorted(fa) if not same_file(fa[n], fb[n])]
if bad:
    print("  differ: %s" % bad[:5])
    sys.exit(1)
PY
}

# both NAME VERB ARGS... (with OUT in ARGS for the output): runs VERB with ARGS, then with ARGS
# and every printed default of a flag that ARGS does not give (nor $skip, a regex of flags that
# do not apply to this run: export's flags of other formats), each with its own output
# ($work/NAME.1, $work/NAME.2), and checks that they agree. The explicit run's added arguments
# are in $work/NAME.args.
skip='^$'
both() {
  local name=$1 verb=$2
  shift 2
  local given
  given=$(printf '%s\n' "$@" | sed -n 's/^--\([^=]*\).*/\1/p' | tr _ - | paste -sd'|')
  mapfile -t defaults < <(explicit "$verb" | grep -Ev -- "^--(${given:-^})=" | grep -Ev -- "$skip")
  printf '%s\n' "${defaults[@]}" >"$work/$name.args"
  local k code1 code2
  # Both runs write $work/NAME (whose path the outputs record), moved to NAME.1, NAME.2.
  for k in 1 2; do
    local args=("${@//OUT/$work/$name}")
    [ "$k" -eq 2 ] && args+=("${defaults[@]}")
    set +e
    "$cli" "$verb" "${args[@]}" >"$work/$name.$k.stdout" 2>"$work/$name.$k.stderr"
    eval "code$k=$?"
    [ -z "${GROUNDCAL_TIMES:-}" ] || echo "$name $k: $SECONDS" >&2
    set -e
    if [ -e "$work/$name" ]; then mv "$work/$name" "$work/$name.$k"; fi
  done
  check "$name: ${#defaults[@]} printed defaults given, the same exit code ($code1, $code2)" \
    '[ "$code1" -eq "$code2" ] && [ "$code1" -le 1 ]'
  [ "$code2" -le 1 ] || sed 's/^/  /' "$work/$name.2.stderr" | head -3
  check "$name: the same output" \
    'same "$work/$name.1" "$work/$name.2" && same "$work/$name.1.stdout" "$work/$name.2.stdout"'
}

"$cli" simulate --scenario "$src/datasets/scenarios/floor_grid.json" --out "$work/grid.json" 2>/dev/null
examples=$src/datasets/examples
both simulate simulate --scenario "$src/datasets/scenarios/floor_grid.json" --out OUT
both solve solve --dataset "$work/grid.json" --out OUT
both refine refine --dataset "$work/grid.json" --out OUT
both refine_mount refine --dataset "$examples/undulating_road.json" --out OUT --model mount
# paper_track has a checkerboard session and ground points: every default method runs.
both compare compare --dataset "$examples/paper_track.json" --out OUT
"$cli" refine --dataset "$work/grid.json" --out "$work/grid-refined.json" 2>/dev/null
both evaluate evaluate --dataset "$work/grid.json" --result "$work/grid-refined.json"
both track track --dataset "$examples/undulating_road.json" --out OUT
skip='^--camera-name='
both export export --result "$work/grid-refined.json" --frame 000003 --format ros --out OUT
skip='^--(base-link|camera-frame|allow-unobserved)='
both export_camera_info export --result "$work/grid-refined.json" --dataset "$work/grid.json" \
  --format camera_info --out OUT
skip='^$'
# render: two frames of the board.
sed -e 's/"frames": [0-9]*/"frames": 2/' "$src/datasets/scenarios/render_board.json" >"$work/board.json"
both render render --scenario "$work/board.json" --out OUT

photos=/usr/share/doc/opencv-doc/examples/data
if [ -f "$photos/left01.jpg" ]; then
  images=("$photos/left01.jpg" "$photos/left02.jpg")
  camera=$photos/left_intrinsics.yml
  target=$src/tests/data/targets/opencv-left-chessboard.json
  both detect detect --images "${images[@]}" --camera "$camera" --target "$target" --out OUT
  # calibrate: Cauchy, every core, the model the target decides (per_frame for this chessboard); without pictures, which are drawn from
  # refined.json (the pictures' verbs below check theirs).
  both calibrate calibrate --images "${images[@]}" --camera "$camera" --target "$target" \
    --out OUT --pictures-every 0
  check "calibrate: the printed defaults include Cauchy and every core, and the model the target decides" \
    'grep -qx -- "--loss=cauchy" "$work/calibrate.args" && grep -Eqx -- "--threads=[1-9][0-9]*" "$work/calibrate.args" && ! grep -q -- "--model=" "$work/calibrate.args" && grep -Eq "\(default: [0-9]+; every core\)$" <("$cli" calibrate --help) && grep -q "(without it: mount; per_frame for a chessboard target" <("$cli" calibrate --help)'
  "$cli" detect --images "${images[@]}" --camera "$camera" --target "$target" \
    --out "$work/left.json" 2>/dev/null
  "$cli" refine --dataset "$work/left.json" --out "$work/left-refined.json" 2>/dev/null
  for verb in overlay bev report; do
    both "$verb" "$verb" --dataset "$work/left.json" --result "$work/left-refined.json" --out OUT
  done
else
  echo "note: no $photos/left01.jpg (opencv-doc): detect, calibrate, overlay, bev, report not run"
fi
check "track: one step per frame, the heading and lateral priors" \
  'grep -qx -- "--max-iterations=1" "$work/track.args" && grep -qx -- "--heading-sigma=1" "$work/track.args" && grep -qx -- "--lateral-sigma=0.3" "$work/track.args"'

finish help_defaults
