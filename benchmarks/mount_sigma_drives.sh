#!/usr/bin/env bash
# Is the mount's sigma from a drive an error bar? render_undulating_road drawn for seeds FIRST..LAST
# (each its own road, noise and wander phases), each calibrated from its images with the mount
# model (heading and lateral priors at the wander's RMS), then the mount against the truth over
# the drives: the reported sigma against the scatter of the mount, and the z-scores. Writes
# mount_sigma_drives.csv (one row per drive and parameter) and mount_sigma_drives.md into OUT.
# About a minute per drive on 2 cores (rendering included).
#   benchmarks/mount_sigma_drives.sh OUT CLI SOURCE_DIR [FIRST LAST]   (default seeds 1..12)
set -euo pipefail
out=$1
cli=$2
src=$3
first=${4:-1}
last=${5:-12}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"
python=python3
[ -x /usr/bin/python3 ] && python=/usr/bin/python3
echo "seed,parameter,truth,estimate,sigma" >"$out/mount_sigma_drives.csv"
for seed in $(seq "$first" "$last"); do
  d="$work/$seed"
  mkdir -p "$d"
  "$python" - "$src/datasets/scenarios/render_undulating_road.json" "$d/scenario.json" "$seed" <<'PY'
import json, random, sys
s = json.load(open(sys.argv[1]))
seed = int(sys.argv[3])
s["seed"] = seed
r = random.Random(seed)
s["drive"]["lateral_wander"]["phase_deg"] = r.uniform(0, 360)
s["drive"]["heading_wander"]["phase_deg"] = r.uniform(0, 360)
json.dump(s, open(sys.argv[2], "w"))
PY
  "$cli" render --scenario "$d/scenario.json" --out "$d/img" 2>/dev/null
  "$cli" calibrate --images "$d/img" --camera "$d/img/camera.json" \
    --target "$src/datasets/targets/render_undulating_road.json" --out "$d/cal" --quiet \
    --pictures-every 0 --heading-sigma 0.7 --lateral-sigma 0.11 >"$d/cal.out" 2>"$d/cal.err" || true
  [ -s "$d/cal/refined.json" ] || { cat "$d/cal.err" >&2; echo "seed $seed: no calibration" >&2; exit 1; }
  "$python" - "$d/scenario.json" "$d/cal/refined.json" "$seed" >>"$out/mount_sigma_drives.csv" <<'PY'
import json, sys
truth = json.load(open(sys.argv[1]))["mount"]
mount = json.load(open(sys.argv[2]))["mount"]
for k in ("yaw", "pitch", "roll", "height", "lateral"):
    print("%s,%s,%.10g,%.10g,%.10g" % (sys.argv[3], k, truth[k], mount[k], mount["sigma"][k]))
PY
  rm -rf "$d"
  echo "seed $seed done" >&2
done
"$python" - "$out/mount_sigma_drives.csv" >"$out/mount_sigma_drives.md" <<'PY'
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
seeds = sorted({int(r["seed"]) for r in rows})
print("## The mount's sigma over drives\n")
print("`benchmarks/mount_sigma_drives.sh`: render_undulating_road (class C road, 10 s at 10 m/s, "
      "body motion from the wheels) drawn for seeds %d-%d, each calibrated from its 300 images "
      "(`--heading-sigma 0.7 --lateral-sigma 0.11`). The reported sigma against the scatter of "
      "the mount over the %d drives (target: within 25 %%) and the z-scores (target: every "
      "|z| < 3).\n" % (seeds[0], seeds[-1], len(seeds)))
print("| parameter | RMS error | scatter over drives | mean sigma | sigma / scatter | RMS z | worst \\|z\\| | met |")
print("|---|---|---|---|---|---|---|---|")
for k in ("yaw", "pitch", "roll", "height", "lateral"):
    rs = [r for r in rows if r["parameter"] == k]
    e = [float(r["estimate"]) - float(r["truth"]) for r in rs]
    s = [float(r["sigma"]) for r in rs]
    est = [float(r["estimate"]) for r in rs]
    m = sum(est) / len(est)
    scatter = math.sqrt(sum((v - m) ** 2 for v in est) / (len(est) - 1))
    rms = math.sqrt(sum(v * v for v in e) / len(e))
    z = [a / b for a, b in zip(e, s)]
    ratio = sum(s) / len(s) / scatter
    worst = max(abs(v) for v in z)
    unit = 1000.0 if k in ("height", "lateral") else 1.0
    u = " mm" if unit > 1 else "°"
    ok = 0.75 <= ratio <= 1.25 and worst < 3
    print("| %s | %.4g%s | %.4g%s | %.4g%s | %.2f | %.2f | %.1f | %s |" % (
        k, rms * unit, u, scatter * unit, u, sum(s) / len(s) * unit, u, ratio,
        math.sqrt(sum(v * v for v in z) / len(z)), worst, "yes" if ok else "**no**"))
print()
PY
cat "$out/mount_sigma_drives.md"
