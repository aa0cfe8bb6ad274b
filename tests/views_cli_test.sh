#!/usr/bin/env bash
# overlay, bev and report (issue 27) on the rendered road (4 frames) and its solve result:
#  - a result of its first two frames with one hostile number (pose.x or pose.lateral at 1e16
#    or 1e300, or at 9e5 m, within the readers' limit): every verb ends, exit 0 (drawn) or 2
#    (the result reader refuses the pose), never 3 and never a hang (each run under `timeout
#    120`; a hang looped for ever, an out-of-memory exited 3); the seconds each took are
#    printed, not checked;
#  - a result of another dataset (no frame id in common, or 46 of 50 frames unknown): exit 2,
#    saying so with the counts, nothing written; a result of 2 of the 4 frames: drawn, with a
#    warning that names the counts.
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
run() {
  local name=$1; shift
  set +e
  timeout 120 "$cli" "$@" >"$work/$name.out" 2>"$work/$name.err"
  code=$?
  set -e
}

"$cli" render --scenario "$src/datasets/scenarios/render_road.json" --out "$work/road" 2>/dev/null
dataset="$work/dataset.json"
run detect detect --images "$work/road" --camera "$work/road/camera.json" \
  --target "$src/datasets/targets/render_road.json" --out "$dataset" --quiet
run solve solve --dataset "$dataset" --out "$work/result.json"
check "detect and solve exit 0" '[ $code -eq 0 ] && grep -q "solved 4 of 4 frames" "$work/solve.err"'

# The first two frames (fewer pictures: a quick test), and edit OUT KEY VALUE: that result with
# frame 1's pose.KEY = VALUE (a JSON number).
python3 - "$dataset" "$work/result.json" "$work/two.json" "$work/two_result.json" <<'PY'
import json, sys
for source, out in ((sys.argv[1], sys.argv[3]), (sys.argv[2], sys.argv[4])):
    d = json.load(open(source))
    d["frames"] = d["frames"][:2]
    json.dump(d, open(out, "w"))
PY
edit() {
  python3 - "$work/two_result.json" "$@" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
r["frames"][1]["pose"][sys.argv[3]] = float(sys.argv[4])
json.dump(r, open(sys.argv[2], "w"))
PY
}
for case in x:1e16 x:1e300 x:9e5 lateral:-1e300 lateral:9e5; do
  key=${case%%:*}
  value=${case#*:}
  name="$key$value"
  edit "$work/$name.json" "$key" "$value"
  for verb in overlay bev report; do
    start=$(date +%s%N)
    run "$verb$name" "$verb" --dataset "$work/two.json" --result "$work/$name.json" \
      --out "$work/$verb$name" --bev-resolution 0.08 --quiet
    seconds=$(awk -v a="$start" -v b="$(date +%s%N)" 'BEGIN { printf "%.2f", (b - a) / 1e9 }')
    echo "$verb, pose.$key = $value: exit $code in $seconds s"
    check "$verb with pose.$key = $value ends, exit 0 or 2 ($code)" \
      '[ $code -eq 0 ] || { [ $code -eq 2 ] && [ ! -e "$work/$verb$name" ]; }'
  done
done
check "a pose 900 km along the road is drawn" \
  '[ -s "$work/overlayx9e5/000001.png" ] && [ -s "$work/bevx9e5/000001.png" ]'

# The frames' ids renamed: a result of another dataset.
python3 - "$work/result.json" "$work" <<'PY'
import copy, json, sys
r = json.load(open(sys.argv[1]))
other = copy.deepcopy(r)
for k, f in enumerate(other["frames"]):
    f["id"] = "other%02d" % k
json.dump(other, open(sys.argv[2] + "/other.json", "w"))
bigger = copy.deepcopy(r)
for k in range(46):
    f = copy.deepcopy(r["frames"][k % 4])
    f["id"] = "extra%02d" % k
    bigger["frames"].append(f)
json.dump(bigger, open(sys.argv[2] + "/bigger.json", "w"))
part = copy.deepcopy(r)
part["frames"] = part["frames"][:2]
json.dump(part, open(sys.argv[2] + "/part.json", "w"))
PY
for verb in overlay bev report; do
  run "${verb}_other" "$verb" --dataset "$dataset" --result "$work/other.json" \
    --out "$work/${verb}_other"
  check "$verb: a result with no frame of the dataset exits 2, nothing written" \
    '[ $code -eq 2 ] && [ ! -e "$work/${verb}_other" ]'
  check "$verb says the result is of another dataset, with the counts" \
    'grep -q "other.json: none of its frames is a frame of the dataset (4 frames; .*dataset.json has 4; its first frame is \"other00\"): the result is of another dataset" "$work/${verb}_other.err"'
  run "${verb}_bigger" "$verb" --dataset "$dataset" --result "$work/bigger.json" \
    --out "$work/${verb}_bigger"
  check "$verb: 46 of the result's 50 frames unknown: exit 2, counted" \
    '[ $code -eq 2 ] && [ ! -e "$work/${verb}_bigger" ] && grep -q "bigger.json: 46 of its frames are not frames of the dataset (50 frames; .*dataset.json has 4; the first is \"extra00\")" "$work/${verb}_bigger.err"'
  run "${verb}_part" "$verb" --dataset "$dataset" --result "$work/part.json" \
    --out "$work/${verb}_part" --bev-resolution 0.08 --quiet
  check "$verb: a result of 2 of the 4 frames is drawn, with a warning" \
    '[ $code -eq 0 ] && grep -q "dataset.json: 2 of its 4 frames (not rejected) are not in .*part.json (the first is \"000002\"; the result has 2 frames)" "$work/${verb}_part.err"'
done
check "the frames not in the result are drawn without a pose" \
  '[ -s "$work/overlay_part/000003.png" ] && [ ! -e "$work/bev_part/000003.png" ] && [ -s "$work/bev_part/000001.png" ]'

finish views_cli_test
