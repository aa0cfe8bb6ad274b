#!/usr/bin/env bash
# groundcal track --stdin end to end: a 60 s class C drive at 20 frames per second
# (undulating_road.json) as JSON Lines piped in, the estimates read back; prints the frames per
# second. Usage: benchmarks/track_pipe.sh GROUNDCAL SOURCE_DIR [FRAMES]
set -euo pipefail
cli=$1
src=$2
frames=${3:-1200}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 - "$src/datasets/scenarios/undulating_road.json" "$work/s.json" "$frames" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s.pop("checkerboard")
s["drive"]["fps"] = 20.0
s["drive"]["frames"] = int(sys.argv[3])
s["road"]["length"] = max(1000.0, 0.5 * int(sys.argv[3]) + 100.0)
json.dump(s, open(sys.argv[2], "w"))
PY
"$cli" simulate --scenario "$work/s.json" --out "$work/d.json" 2>/dev/null
python3 - "$work/d.json" "$work/frames.jsonl" "$work/header.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
with open(sys.argv[2], "w") as f:
    for frame in d.pop("frames"):
        f.write(json.dumps(frame) + "\n")
json.dump(d, open(sys.argv[3], "w"))
PY
start=$(date +%s.%N)
"$cli" track --stdin --dataset-header "$work/header.json" --loss huber < "$work/frames.jsonl" \
  2>/dev/null | wc -l > "$work/count"
end=$(date +%s.%N)
awk -v n="$(cat "$work/count")" -v s="$start" -v e="$end" \
  'BEGIN { printf "track --stdin: %d frames in %.2f s: %.0f frames per second\n", n, e - s, n / (e - s) }'
