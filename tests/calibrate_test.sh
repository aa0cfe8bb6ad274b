#!/usr/bin/env bash
# groundcal calibrate: on the rendered road (4 frames), exit 0, the four files in --out
# (dataset.json, closed_form.json, refined.json, calibration.yaml in OpenCV's YAML) and the
# pictures (overlays/, bev/; the overlay and bev verbs draw the same), the mount's
# pitch, roll and height within 3 sigma of the truth, the per-frame model's median; every frame
# refused: exit 1, the reasons counted, the detections kept and no calibration.yaml; bad usage
# and an output that is an input: exit 2, nothing written; opencv-doc's chessboard photographs
# with the per-frame model (skipped, saying so, without opencv-doc).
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
# within VALUE TRUTH SIGMA K: |VALUE - TRUTH| <= K SIGMA
within() { awk -v v="$1" -v t="$2" -v s="$3" -v k="$4" 'BEGIN { d = v - t; if (d < 0) d = -d; exit !(d <= k * s) }'; }
# number NAME FILE: the value and the sigma printed as "NAME V ± S"
# png_size FILE: "WIDTH x HEIGHT" from the PNG's header (its IHDR chunk).
png_size() {
  [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || return 1
  local w h
  w=$(od -An -tu1 -j16 -N4 "$1" | awk '{print (($1 * 256 + $2) * 256 + $3) * 256 + $4}')
  h=$(od -An -tu1 -j20 -N4 "$1" | awk '{print (($1 * 256 + $2) * 256 + $3) * 256 + $4}')
  echo "$w x $h"
}
value() { sed -n "s/^ *$1 \([-0-9.]*\) ± \([0-9.]*\) .*/\1/p" "$2"; }
sigma() { sed -n "s/^ *$1 \([-0-9.]*\) ± \([0-9.]*\) .*/\2/p" "$2"; }

"$cli" render --scenario "$src/datasets/scenarios/render_road.json" --out "$work/road" 2>/dev/null
target="$src/datasets/targets/render_road.json"

run mount calibrate --images "$work/road" --camera "$work/road/camera.json" --target "$target" \
  --out "$work/cal" --quiet
check "calibrate exits 0" '[ $code -eq 0 ]'
for f in dataset.json closed_form.json refined.json calibration.yaml; do
  check "writes $f" '[ -s "$work/cal/$f" ]'
done
check "calibration.yaml is OpenCV's YAML" \
  '[ "$(head -1 "$work/cal/calibration.yaml")" = "%YAML:1.0" ] && grep -q "^format: groundcal-calibration" "$work/cal/calibration.yaml"'
check "the matrix is an opencv-matrix" 'grep -q "^ground_from_camera: !!opencv-matrix" "$work/cal/calibration.yaml"'
check "prints the mount and the frames" 'grep -q "(mount, 1 sigma)" "$work/mount.out" && grep -q "frames: 4 of 4 used, 0 refused" "$work/mount.out"'
# render_road's mount: pitch -6, roll 0.7, height 1.35.
check "pitch within 3 sigma of the truth" 'within "$(value pitch "$work/mount.out")" -6.0 "$(sigma pitch "$work/mount.out")" 3'
check "roll within 3 sigma of the truth" 'within "$(value roll "$work/mount.out")" 0.7 "$(sigma roll "$work/mount.out")" 3'
check "height within 3 sigma of the truth" 'within "$(value height "$work/mount.out")" 1.35 "$(sigma height "$work/mount.out")" 3'
check "the held numbers say so" 'grep -q "yaw .* (not observed: held at its seed)" "$work/mount.out"'
held="yaw and lateral are not observed: nothing in these frames tells them apart from the vehicle's own motion, so they are held at their seed"
check "... and one sentence says what that means and how to change it" \
  'grep -qF "$held" "$work/mount.out" && grep -qF -- "--heading-sigma S" "$work/mount.out"'
check "the report says it too, and 'not observed' for their sigma" \
  'grep -qF "$held" "$work/cal/report.html" && grep -qF "<td>not observed</td>" "$work/cal/report.html" && grep -qF "$held" "$work/cal/report.md"'
check "calibration.yaml: their sigma .Nan (NaN, never 0), and the sentence as a comment" \
  'grep -qx "   yaw: .Nan" "$work/cal/calibration.yaml" && grep -qx "   lateral: .Nan" "$work/cal/calibration.yaml" && grep -qF "# $held" "$work/cal/calibration.yaml"'
run held_export export --result "$work/cal/refined.json" --format urdf --out "$work/cam.urdf"
check "export --format urdf of the drive's mount: exit 2 naming the held yaw ($code)" \
  '[ $code -eq 2 ] && grep -qF "the mount'"'"'s yaw and lateral are not observed" "$work/held_export.err" && [ ! -e "$work/cam.urdf" ]'
check "the images are relative to --out" 'grep -q "\"image\": \"../road/000000.jpg\"" "$work/cal/dataset.json"'
run evaluate evaluate --dataset "$work/road/dataset.json" --result "$work/cal/refined.json"
check "refined.json is a result evaluate reads" '[ $code -eq 0 ]'
check "the command line is kept" 'grep -q "^command_line: .*calibrate --images" "$work/cal/calibration.yaml"'

check "an overlay and a bird's-eye view per frame" '[ $(ls "$work/cal/overlays" | grep -c "^00000[0-3].png$") -eq 4 ] && [ $(ls "$work/cal/bev" | grep -c "\.png$") -eq 4 ]'
check "the overlay is a PNG of the photo's size" '[ "$(png_size "$work/cal/overlays/000000.png")" = "1280 x 720" ]'
check "the bird's-eye view is 2 to 40 m by 16 m at 2 cm" '[ "$(png_size "$work/cal/bev/000000.png")" = "800 x 1900" ]'
run overlay overlay --dataset "$work/cal/dataset.json" --result "$work/cal/refined.json" --out "$work/ov" --quiet
check "overlay on calibrate's output" '[ $code -eq 0 ] && cmp -s "$work/ov/000002.png" "$work/cal/overlays/000002.png"'
run bev bev --dataset "$work/cal/dataset.json" --result "$work/cal/refined.json" --out "$work/bev" \
  --bev-far 20 --bev-resolution 0.05 --quiet
check "bev with its own range" '[ $code -eq 0 ] && [ "$(png_size "$work/bev/000000.png")" = "320 x 360" ]'
run badbev bev --dataset "$work/cal/dataset.json" --result "$work/cal/refined.json" --out "$work/bev2" --bev-resolution 0
check "a bad bev range exits 2, nothing written" '[ $code -eq 2 ] && [ ! -e "$work/bev2" ]'

# The lines' offsets: exact in render_road's target (held); measured to 1 cm in a copy, so
# calibrate refines them under that prior and writes them into refined.json.
check "exact offsets are held" '! grep -q "line_offsets" "$work/cal/refined.json"'
sed 's/"offsets": \[-5.25, -1.75, 1.75, 5.25\],/&\n     "offset_sigma": 0.01,/' "$target" >"$work/target_sigma.json"
run offsets calibrate --images "$work/road" --camera "$work/road/camera.json" \
  --target "$work/target_sigma.json" --out "$work/cal_sigma" --quiet --pictures-every 0
check "offsets measured to offset_sigma are refined" '[ $code -eq 0 ] && grep -q "offset_sigma" "$work/target_sigma.json" && grep -q "\"line_offsets\"" "$work/cal_sigma/refined.json"'
run offsets_held calibrate --images "$work/road" --camera "$work/road/camera.json" \
  --target "$work/target_sigma.json" --out "$work/cal_held" --quiet --pictures-every 0 --noestimate_offsets
check "unless --noestimate_offsets" '[ $code -eq 0 ] && ! grep -q "line_offsets" "$work/cal_held/refined.json"'

# Which frames are drawn: without --pictures-every, at most 50 spread over a long recording and
# every refused frame; with it, every N-th. 120 frames (the four photographs over and over, one
# marked refused) solved in closed form.
python3 - "$work/cal/dataset.json" "$work/long.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
frames = []
for k in range(120):
    f = dict(d["frames"][k % 4])
    f["id"] = "f%03d" % k
    f["image"] = "cal/" + f["image"]
    if k == 7:
        f["rejected"] = "marked refused by the test"
    frames.append(f)
d["frames"] = frames
json.dump(d, open(sys.argv[2], "w"))
PY
run long_solve solve --dataset "$work/long.json" --out "$work/long_result.json"
run long_default overlay --dataset "$work/long.json" --result "$work/long_result.json" --out "$work/long_ov" --quiet
check "by default 20 of 120 frames (every 6th) and the refused one" '[ $code -eq 0 ] && [ $(ls "$work/long_ov" | grep -c "\.png$") -eq 21 ] && [ -e "$work/long_ov/f007.png" ] && [ -e "$work/long_ov/f114.png" ] && [ ! -e "$work/long_ov/f001.png" ] && [ ! -e "$work/long_ov/f115.png" ]'
run long_every overlay --dataset "$work/long.json" --result "$work/long_result.json" --out "$work/long_ov1" --quiet --pictures-every 1
check "--pictures-every 1: all 120" '[ $code -eq 0 ] && [ $(ls "$work/long_ov1" | grep -c "\.png$") -eq 120 ]'

run per_frame calibrate --images "$work/road" --camera "$work/road/camera.json" --target "$target" \
  --out "$work/cal2" --quiet --model per_frame --pictures-every 0
check "per_frame exits 0" '[ $code -eq 0 ]'
check "per_frame gives the median" 'grep -q "median of 4 per-frame poses" "$work/per_frame.out" && grep -q "^pose_from: median of 4 per-frame poses" "$work/cal2/calibration.yaml"'
check "per_frame pitch near the truth" 'within "$(value pitch "$work/per_frame.out")" -6.0 0.01 1'
check "--pictures-every 0: no pictures" '[ ! -e "$work/cal2/overlays" ] && [ ! -e "$work/cal2/bev" ]'

# Every frame refused: flat grey images.
mkdir -p "$work/grey"
for i in 0 1 2; do
  { printf 'P5\n1280 720\n255\n'; head -c $((1280 * 720)) /dev/zero | tr '\0' '\200'; } >"$work/grey/$i.pgm"
done
run refused calibrate --images "$work/grey" --camera "$work/road/camera.json" --target "$target" \
  --out "$work/cal3" --quiet
check "all refused exits 1" '[ $code -eq 1 ]'
check "says no calibration, the reasons counted" 'grep -q "no calibration: all 3 frames refused" "$work/refused.err" && grep -q "^  3 x " "$work/refused.err"'
check "keeps the detections" '[ -s "$work/cal3/dataset.json" ]'
check "no calibration.yaml" '[ ! -e "$work/cal3/calibration.yaml" ]'

# Bad usage.
run nocamera calibrate --images "$work/road" --target "$target" --out "$work/cal4"
check "no --camera exits 2" '[ $code -eq 2 ] && grep -q -- "--camera is required" "$work/nocamera.err"'
check "nothing written" '[ ! -e "$work/cal4" ]'
run badmodel calibrate --images "$work/road" --camera "$work/road/camera.json" --target "$target" \
  --out "$work/cal5" --model nonsense
check "a bad --model exits 2" '[ $code -eq 2 ] && [ ! -e "$work/cal5" ]'
cp "$work/road/camera.json" "$work/cam.json"
mkdir -p "$work/cal6"
cp "$work/cam.json" "$work/cal6/calibration.yaml"
run overinput calibrate --images "$work/road" --camera "$work/cal6/calibration.yaml" \
  --target "$target" --out "$work/cal6"
check "an output that is an input exits 2" '[ $code -eq 2 ] && cmp -s "$work/cam.json" "$work/cal6/calibration.yaml"'

# Issue #27.2: the pictures over the images. The images in --out/overlays: their overlays
# would replace them; exit 2, the images intact, nothing written.
mkdir -p "$work/cal7/overlays"
cp "$work/road/"*.jpg "$work/cal7/overlays/"
for f in "$work/road/"*.jpg; do mv "$work/cal7/overlays/$(basename "$f")" "$work/cal7/overlays/$(basename "$f" .jpg).png"; done
cp "$work/road/000000.jpg" "$work/cal7-000000.jpg"
run overimages calibrate --images "$work/cal7/overlays" --camera "$work/road/camera.json" \
  --target "$target" --out "$work/cal7" --quiet
check "overlays over the images: exit 2, the image named, intact, nothing written" \
  '[ $code -eq 2 ] && grep -qF -- "--out $work/cal7/overlays/000000.png is the same file as the image" "$work/overimages.err" && cmp -s "$work/cal7/overlays/000000.png" "$work/cal7-000000.jpg" && [ ! -e "$work/cal7/dataset.json" ]'
# The overlay verb with --out the images' folder: the same.
cp -r "$work/road" "$work/road2"
for f in "$work/road2/"*.jpg; do mv "$f" "${f%.jpg}.png"; done
sed -e 's/\.jpg"/.png"/' "$work/road2/dataset.json" >"$work/road2/d.json"
run overlay_over overlay --dataset "$work/road2/d.json" --result "$work/cal/refined.json" \
  --out "$work/road2" --quiet
check "overlay --out the images' folder: exit 2, the image intact" \
  '[ $code -eq 2 ] && grep -qF "is the same file as the image" "$work/overlay_over.err" && cmp -s "$work/road2/000000.png" "$work/cal7-000000.jpg"'
# Issue #27 (smaller): '#' in an image's name made it a video frame, which the views skipped.
mkdir -p "$work/hash"
cp "$work/road/000000.jpg" "$work/hash/a#1.jpg"
sed -e 's|"image": "../road/000000.jpg"|"image": "../hash/a#1.jpg"|' "$work/cal/dataset.json" >"$work/cal/hash.json"
run hash overlay --dataset "$work/cal/hash.json" --result "$work/cal/refined.json" \
  --out "$work/hash-ov" --quiet --pictures-every 1
check "an image named a#1.jpg is drawn, not taken for a video's frame" \
  'grep -q "a#1.jpg" "$work/cal/hash.json" && [ $code -eq 0 ] && [ -f "$work/hash-ov/000000.png" ] && cmp -s "$work/hash-ov/000000.png" "$work/cal/overlays/000000.png"'

# Issue #27.4: the views read a photograph's header before decoding it too: a PNG that declares
# 32000 x 32000 pixels (decoded: 3.1 GB) is refused, exit 2, naming the file.
{ printf '\211PNG\r\n\032\n\0\0\0\rIHDR\0\0\175\0\0\0\175\0\010\006\0\0\0'; head -c 64 /dev/zero; } >"$work/hash/bomb.png"
sed -e 's|"image": "../road/000000.jpg"|"image": "../hash/bomb.png"|' "$work/cal/dataset.json" >"$work/cal/bomb.json"
run bomb overlay --dataset "$work/cal/bomb.json" --result "$work/cal/refined.json" \
  --out "$work/bomb-ov" --quiet --pictures-every 1
check "overlay of a 32000 x 32000 PNG header: exit 2, the file named, nothing written" \
  '[ $code -eq 2 ] && grep -qF "bomb.png: the image is 32000x32000 pixels, beyond the limit" "$work/bomb.err" && [ ! -e "$work/bomb-ov" ]'

# opencv-doc's chessboard photographs, per frame.
data=/usr/share/doc/opencv-doc/examples/data
if ls "$data"/left0[1-9].jpg >/dev/null 2>&1; then
  run board calibrate --images "$data/left0[1-9].jpg" --camera "$data/left_intrinsics.yml" \
    --target "$src/tests/data/targets/opencv-left-chessboard.json" --out "$work/board" \
    --model per_frame --quiet
  check "the chessboard photographs calibrate (exit 0 or 1)" '[ $code -le 1 ] && [ -s "$work/board/calibration.yaml" ]'
  check "and say how many were used" 'grep -q "^frames: [0-9]* of [0-9]* used" "$work/board.out"'
else
  echo "opencv-doc's chessboard photographs are not installed: their part is skipped"
fi
finish calibrate
