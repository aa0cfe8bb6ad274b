#!/usr/bin/env bash
# calibrate end to end on a rendered drive: render_undulating_road's 300 frames of 1280x720 (JPEG,
# distortion, noise, body motion), then `groundcal calibrate` with its defaults (pictures of 50
# frames, the report), timed step by step from calibrate's own log. Writes calibrate.csv (step,
# seconds) and calibrate.md into OUT.
#   benchmarks/calibrate_speed.sh OUT CLI SOURCE_DIR [FRAMES]
set -euo pipefail
out=$1
cli=$2
src=$3
frames=${4:-300}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"
python=python3
[ -x /usr/bin/python3 ] && python=/usr/bin/python3
"$python" - "$src/datasets/scenarios/render_undulating_road.json" "$work/scenario.json" "$frames" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["drive"]["frames"] = int(sys.argv[3])
json.dump(s, open(sys.argv[2], "w"))
PY
"$cli" render --scenario "$work/scenario.json" --out "$work/img" 2>/dev/null
# The wander's RMS as the heading and lateral priors (refine_mount_test).
start=$(date +%s.%N)
"$cli" calibrate --images "$work/img" --camera "$work/img/camera.json" \
  --target "$src/datasets/targets/render_undulating_road.json" --out "$work/cal" \
  --heading-sigma 0.7 --lateral-sigma 0.11 >"$work/cal.out" 2>"$work/cal.err" || true
end=$(date +%s.%N)
line=$(grep -o 'calibrate took .*' "$work/cal.err" | tail -1)
[ -n "$line" ] || { cat "$work/cal.err" >&2; echo "calibrate_speed: calibrate failed" >&2; exit 1; }
wall=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.2f", b - a }')
pictures=$(ls "$work/cal/overlays" 2>/dev/null | wc -l)
{
  echo "step,seconds"
  echo "$line" | sed 's/^calibrate took //' | tr ',' '\n' | sed 's/^ *//; s/ s$//' |
    awk '{ v = $NF; $NF = ""; sub(/ $/, ""); print $0 "," v }'
  echo "wall (process),$wall"
} >"$out/calibrate.csv"
"$python" - "$out/calibrate.csv" "$frames" "$pictures" "$(nproc)" >"$out/calibrate.md" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))[1:]
t = {k: float(v) for k, v in rows}
frames, pictures, cores = sys.argv[2], sys.argv[3], sys.argv[4]
steps = ["detect", "closed form", "refine", "check", "pictures", "report"]
largest = max(steps, key=lambda k: t.get(k, 0.0))
print("## calibrate, end to end\n")
print("`benchmarks/calibrate_speed.sh`: render_undulating_road's %s frames of 1280x720 through "
      "`groundcal calibrate` with its defaults (mount model, Cauchy loss, the offsets refined; "
      "overlays and bird's-eye views of %s frames; the report), on %s cores. Steps from "
      "calibrate's log, wall time.\n" % (frames, pictures, cores))
print("| step | s | share |\n|---|---|---|")
for k in steps + ["total"]:
    print("| %s | %.2f | %s |" % (k, t.get(k, 0.0), "%.0f %%" % (100 * t.get(k, 0.0) / t["total"]) if k != "total" else ""))
print("| the whole process (start-up, reading the images' list) | %.2f | |\n" % t["wall (process)"])
ok = t["wall (process)"] < 60.0
print("Target: under a minute for 300 frames with the report: %s (%.1f s). The largest step: %s "
      "(%.0f %% of the time)%s.\n" % ("yes" if ok else "**no**", t["wall (process)"], largest,
      100 * t[largest] / t["total"], "" if largest == "detect" else "; the issue asks detection to dominate: **not met**"))
PY
cat "$out/calibrate.md"
