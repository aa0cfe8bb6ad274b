#!/usr/bin/env bash
# groundcal track: a dataset replayed (one JSON line per frame with the keys of dataset-format.md's
# "Track output", valid at the end of a 10 s drive); --stdin with --dataset-header (a malformed
# line and a line that is not a frame reported with their line numbers on stderr and skipped, a
# blank line ignored, an estimate per frame on stdout, flushed per frame: read back while the
# input is still open; end of input ends cleanly, exit 0); the rendered road through the image
# front end (--images); bad usage and an output that is an input: exit 2, nothing written.
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
run() {
  local name=$1; shift
  set +e
  "$cli" "$@" >"$work/$name.out" 2>"$work/$name.err"
  code=$?
  set -e
}
python3 - "$src/datasets/scenarios/undulating_road.json" "$work/scenario.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s.pop("checkerboard")
s["drive"]["fps"] = 20.0
s["drive"]["frames"] = 200
json.dump(s, open(sys.argv[2], "w"))
PY
"$cli" simulate --scenario "$work/scenario.json" --out "$work/drive.json" 2>/dev/null

run replay track --dataset "$work/drive.json" --out "$work/drive.jsonl" --loss huber --quiet
check "--dataset: exit 0 ($code)" '[ $code -eq 0 ]'
check "--dataset: one line per frame" '[ "$(wc -l < "$work/drive.jsonl")" -eq 200 ]'
python3 - "$work/drive.jsonl" > "$work/replay.check" <<'PY'
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
keys = {"id", "time", "used", "pose", "sigma", "mount", "mount_sigma", "state", "progress",
        "latency_ms", "state_reason", "unobservable", "frames_used", "change_chi2"}
pose = {"yaw", "pitch", "roll", "height", "lateral"}
print("keys", all(keys <= set(e) for e in lines))
print("pose", all(set(e["pose"]) == pose and set(e["mount_sigma"]) == pose for e in lines))
print("used", all(e["used"] for e in lines))
print("first", lines[0]["state"], lines[0]["progress"] < 100)
print("last", lines[-1]["state"], lines[-1]["progress"])
m, s = lines[-1]["mount"], lines[-1]["mount_sigma"]
truth = {"yaw": 0.5, "pitch": -6.0, "roll": 0.3, "height": 1.3, "lateral": 0.2}
print("within", all(abs(m[k] - truth[k]) <= 3 * s[k] for k in truth))
PY
check "--dataset: every key of the track output" 'grep -qx "keys True" "$work/replay.check"'
check "--dataset: the five numbers of a pose" 'grep -qx "pose True" "$work/replay.check"'
check "--dataset: every frame used" 'grep -qx "used True" "$work/replay.check"'
check "--dataset: calibrating at first" 'grep -qx "first calibrating True" "$work/replay.check"'
check "--dataset: valid at the end" 'grep -qx "last valid 100.0" "$work/replay.check"'
check "--dataset: the mount within 3 sigma of the truth" 'grep -qx "within True" "$work/replay.check"'

# --stdin: the frames as JSON Lines, with a malformed line (3), a line that is not a frame (5)
# and a blank one (7) among them.
python3 - "$work/drive.json" "$work/frames.jsonl" "$work/header.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
frames = d.pop("frames")
with open(sys.argv[2], "w") as f:
    for i, frame in enumerate(frames[:40]):
        if i == 2:
            f.write('{"id": "broken", "lines": [\n')
        if i == 4:
            f.write('[1, 2, 3]\n')
        if i == 6:
            f.write('\n')
        f.write(json.dumps(frame) + "\n")
json.dump(d, open(sys.argv[3], "w"))
PY
set +e
"$cli" track --stdin --dataset-header "$work/header.json" --loss huber < "$work/frames.jsonl" \
  > "$work/stdin.out" 2> "$work/stdin.err"
code=$?
set -e
check "--stdin: exit 0 at the end of input ($code)" '[ $code -eq 0 ]'
check "--stdin: one estimate per frame" '[ "$(wc -l < "$work/stdin.out")" -eq 40 ]'
check "--stdin: the last frame's estimate written" 'tail -1 "$work/stdin.out" | grep -q "\"id\":\"000039\""'
check "--stdin: the malformed line reported with its number" 'grep -q "<stdin>:3" "$work/stdin.err"'
check "--stdin: the line that is not a frame reported" 'grep -q "<stdin>:6" "$work/stdin.err"'
check "--stdin: two lines skipped" 'grep -q "2 malformed lines skipped" "$work/stdin.err"'
check "--stdin: the same estimates as --dataset" \
  '[ "$(head -2 "$work/stdin.out" | sed "s/\"latency_ms\":[^}]*//")" = "$(head -2 "$work/drive.jsonl" | sed "s/\"latency_ms\":[^}]*//")" ]'

# Flushed per frame: an estimate comes back while the input is still open.
mkfifo "$work/in"
"$cli" track --stdin --dataset-header "$work/header.json" < "$work/in" > "$work/live.out" 2>/dev/null &
pid=$!
exec 3> "$work/in"
head -1 "$work/frames.jsonl" >&3
for _ in $(seq 100); do [ -s "$work/live.out" ] && break; sleep 0.1; done
check "--stdin: the estimate is written before the input ends" '[ "$(wc -l < "$work/live.out")" -eq 1 ]'
exec 3>&-
wait $pid

# A clock's jump (#27.5): one frame with time 1e9 is skipped, reported with its line number, and
# the frames after it are used; a real jump (3 frames in a row going on from it) is taken; a bad
# first time is left behind (the calibration starts again); before, every frame after the 1e9 was
# refused as "before the last frame's".
python3 - "$work/drive.json" "$work" <<'PY'
import json, sys
frames = json.load(open(sys.argv[1]))["frames"]
def write(name, edit):
    with open(f"{sys.argv[2]}/{name}.jsonl", "w") as f:
        for i, frame in enumerate(frames):
            f.write(json.dumps(edit(i, dict(frame))) + "\n")
def glitch(i, frame):
    if i == 30: frame["time"] = 1e9
    return frame
def pause(i, frame):
    if i >= 30: frame["time"] += 600.0
    return frame
def first(i, frame):
    if i == 0: frame["time"] = 1e9
    return frame
write("glitch", glitch)
write("pause", pause)
write("first", first)
PY
for case in glitch pause first; do
  set +e
  "$cli" track --stdin --dataset-header "$work/header.json" --loss huber < "$work/$case.jsonl" \
    > "$work/$case.out" 2> "$work/$case.err"
  code=$?
  set -e
  python3 - "$work/$case.out" > "$work/$case.check" <<'PY'
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
print("count", len(lines))
print("refused", sum(not e["used"] for e in lines))
print("last", lines[-1]["id"], lines[-1]["used"], lines[-1]["state"])
PY
  check "--stdin $case: exit 0 ($code)" '[ $code -eq 0 ]'
done
check "--stdin: the 1e9 frame skipped, its line named" \
  'grep -q "<stdin>:31: frame 000030: time 1000000000 s is .* more than --max-time-gap 10 s: skipped" "$work/glitch.err"'
check "--stdin: after the 1e9 frame, every frame used" \
  'grep -qx "count 199" "$work/glitch.check" && grep -qx "refused 0" "$work/glitch.check" && grep -qx "last 000199 True valid" "$work/glitch.check"'
check "--stdin: the skip counted at the end" 'grep -q "1 frames skipped for a time jump" "$work/glitch.err"'
check "--stdin: a pause of 600 s: 2 frames skipped, then the stream goes on" \
  'grep -qx "count 198" "$work/pause.check" && grep -q "time jumped from .* to 6" "$work/pause.err" && grep -qx "last 000199 True valid" "$work/pause.check"'
check "--stdin: a bad first time: left behind after 3 frames, the calibration again" \
  'grep -q "jumped back from 1000000000 s" "$work/first.err" && grep -qx "last 000199 True valid" "$work/first.check"'
run gap track --stdin --dataset-header "$work/header.json" --max-time-gap 0 < /dev/null
check "--max-time-gap 0: exit 2" '[ $code -eq 2 ] && grep -q "max-time-gap" "$work/gap.err"'

# Standard input empty, a directory, closed: said in words.
run empty track --stdin --dataset-header "$work/header.json" < /dev/null
check "--stdin empty: exit 1, said" \
  '[ $code -eq 1 ] && grep -q "standard input ended before any frame (it was empty)" "$work/empty.err"'
run directory track --stdin --dataset-header "$work/header.json" < "$work"
check "--stdin a directory: exit 2, said" \
  '[ $code -eq 2 ] && grep -q "standard input is a directory" "$work/directory.err"'
run closed track --stdin --dataset-header "$work/header.json" <&-
check "--stdin closed: exit 2, said" \
  '[ $code -eq 2 ] && grep -q "cannot read standard input" "$work/closed.err"'

# --dataset is read frame by frame: a file that breaks a rule after many frames is refused with
# the whole reader's message (the repeated id), and --out stays as it was.
python3 - "$work/drive.json" "$work/repeat.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["frames"][150]["id"] = d["frames"][20]["id"]
json.dump(d, open(sys.argv[2], "w"))
PY
echo keep > "$work/repeat.jsonl"
run repeat track --dataset "$work/repeat.json" --out "$work/repeat.jsonl" --quiet
check "--dataset with a repeated id: exit 2, the message of the reader, --out kept" \
  '[ $code -eq 2 ] && grep -q "frames\[150\].id: frame id \"000020\" is also frames\[20\]: ids must be unique" "$work/repeat.err" && [ "$(cat "$work/repeat.jsonl")" = keep ]'
run repeat_pipe track --dataset <(cat "$work/repeat.json") --out "$work/repeat.jsonl" --quiet
check "--dataset from a pipe with a repeated id: exit 2, the same message" \
  '[ $code -eq 2 ] && grep -q "frames\[150\].id: frame id \"000020\" is also frames\[20\]: ids must be unique" "$work/repeat_pipe.err"'

# The rendered road through the image front end.
python3 - "$src/datasets/scenarios/render_road.json" "$work/render.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["drive"]["frames"] = 6
json.dump(s, open(sys.argv[2], "w"))
PY
"$cli" render --scenario "$work/render.json" --out "$work/road" 2>/dev/null
run images track --images "$work/road" --camera "$work/road/camera.json" \
  --target "$src/datasets/targets/render_road.json" --out "$work/road.jsonl" --quiet
check "--images: exit 0 ($code)" '[ $code -eq 0 ]'
check "--images: one line per image" '[ "$(wc -l < "$work/road.jsonl")" -eq 6 ]'
check "--images: frames used" '[ "$(grep -c "\"used\":true" "$work/road.jsonl")" -ge 5 ]'

# Bad usage.
run noheader track --stdin
check "--stdin without --dataset-header: exit 2" '[ $code -eq 2 ] && grep -q "dataset-header" "$work/noheader.err"'
run both track --dataset "$work/drive.json" --stdin --dataset-header "$work/header.json"
check "--stdin with --dataset: exit 2" '[ $code -eq 2 ]'
run stdinout track --stdin --dataset-header "$work/header.json" --out "$work/s.jsonl"
check "--stdin with --out: exit 2" '[ $code -eq 2 ] && grep -q "standard output" "$work/stdinout.err"'
set +e
"$cli" track --stdin --dataset-header "$work/header.json" < "$work/frames.jsonl" > /dev/full 2> "$work/full.err"
code=$?
set -e
check "--stdin to a full disk: exit 2, said" '[ $code -eq 2 ] && grep -q "cannot write" "$work/full.err"'
run none track --out "$work/x.jsonl"
check "no input: exit 2, nothing written" '[ $code -eq 2 ] && [ ! -e "$work/x.jsonl" ]'
cp "$work/drive.json" "$work/keep.json"
run over track --dataset "$work/drive.json" --out "$work/drive.json"
check "--out over --dataset: exit 2, the dataset intact" '[ $code -eq 2 ] && cmp -s "$work/drive.json" "$work/keep.json"'
run window track --dataset "$work/drive.json" --out "$work/w.jsonl" --window 1
check "--window 1: exit 2 naming it" '[ $code -eq 2 ] && grep -q "window" "$work/window.err"'
run limits track --dataset "$work/drive.json" --out "$work/l.jsonl" --limits pitch=-1
check "--limits without MIN:MAX: exit 2" '[ $code -eq 2 ] && grep -q "limits" "$work/limits.err"'
finish track_cli
