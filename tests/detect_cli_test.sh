#!/usr/bin/env bash
# groundcal detect: exit 2 with a message naming the file for a bad camera or target file (the
# key's path), an image of another size than the camera's (both sizes), a missing image, an empty
# directory, a glob matching nothing, a missing --out folder, an output that is an input, bad
# --every/--start/--whole-image-every, with nothing written; exit 1 when every frame is refused (each reason on
# stderr, the dataset written with them), an undecodable image among others a refused frame;
# the paths from --images as a comma list and as the arguments after the flags; and on
# opencv-doc's chessboard photographs (skipped, saying so, without opencv-doc) exit 0, every
# frame found, a dataset that `groundcal solve` solves, and --debug-dir's files; a video's
# frames by --every/--start/--end, a video cut short or ending before --start: exit 2; the
# progress bar on a terminal (script(1)) only, and not with --quiet; the band search after the
# first frame of the rendered road, and --whole-image-every 1.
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
# pgm FILE WIDTH HEIGHT: a flat grey binary PGM.
pgm() {
  { printf 'P5\n%d %d\n255\n' "$2" "$3"; head -c $(($2 * $3)) /dev/zero | tr '\0' '\200'; } >"$1"
}

board="$src/tests/data/targets/opencv-left-chessboard.json"
cat >"$work/cam.json" <<'EOF'
{"width": 160, "height": 120, "fx": 125.0, "fy": 125.0, "cx": 79.5, "cy": 59.5,
 "distortion": [0.0, 0.0, 0.0, 0.0, 0.0]}
EOF
mkdir -p "$work/frames" "$work/empty" "$work/out"
pgm "$work/frames/a.pgm" 160 120
echo "not an image" >"$work/frames/b.pgm"
pgm "$work/frames/c.pgm" 160 120
echo "{}" >"$work/frames/notes.json"
pgm "$work/wide.pgm" 200 100
cp "$work/cam.json" "$work/cam-copy.json"

run help detect --help
check "--help: exit 0, usage and the flags" \
  '[ $code -eq 0 ] && grep -q "^Usage: groundcal detect --images PATH" "$work/help.out" && grep -q -- "--debug-dir" "$work/help.out" && grep -q -- "--every" "$work/help.out"'

run badcam detect --images "$work/frames" --camera "$src/tests/data/cameras/bad/json-unknown-key.json" \
  --target "$board" --out "$work/out/d.json"
check "bad camera file: exit 2, the file and the key" \
  '[ $code -eq 2 ] && grep -q "json-unknown-key.json: f: unknown key" "$work/badcam.err" && [ ! -e "$work/out/d.json" ]'
run badtarget detect --images "$work/frames" --camera "$work/cam.json" \
  --target "$src/tests/data/bad-targets/02-version-2.json" --out "$work/out/d.json"
check "bad target file: exit 2, the file and the key" \
  '[ $code -eq 2 ] && grep -q "02-version-2.json: version: unsupported version 2" "$work/badtarget.err" && [ ! -e "$work/out/d.json" ]'

run size detect --images "$work/frames/a.pgm" "$work/wide.pgm" --camera "$work/cam.json" \
  --target "$board" --out "$work/out/d.json" --debug-dir "$work/out/debug"
check "image of another size: exit 2, both sizes, nothing written" \
  '[ $code -eq 2 ] && grep -qF "wide.pgm: the image is 200x100, the camera'"'"'s ($work/cam.json) is 160x120" "$work/size.err" && [ ! -e "$work/out/d.json" ] && [ ! -e "$work/out/debug" ] && [ -z "$(ls -A "$work/out")" ]'

run missing detect --images "$work/frames/none.png" --camera "$work/cam.json" --target "$board" \
  --out "$work/out/d.json"
check "missing image: exit 2, the file" \
  '[ $code -eq 2 ] && grep -qF "$work/frames/none.png: no such file or directory" "$work/missing.err" && [ ! -e "$work/out/d.json" ]'
run empty detect --images "$work/empty" --camera "$work/cam.json" --target "$board" --out "$work/out/d.json"
check "empty directory: exit 2, the directory" \
  '[ $code -eq 2 ] && grep -qF "$work/empty: the directory has no image file" "$work/empty.err" && [ ! -e "$work/out/d.json" ]'
run noglob detect --images "$work/frames/*.jpg" --camera "$work/cam.json" --target "$board" --out "$work/out/d.json"
check "glob matching nothing: exit 2" \
  '[ $code -eq 2 ] && grep -qF "$work/frames/*.jpg: the glob matches nothing" "$work/noglob.err"'
run nofolder detect --images "$work/frames" --camera "$work/cam.json" --target "$board" --out "$work/none/d.json"
check "--out in a missing folder: exit 2 before reading" \
  '[ $code -eq 2 ] && grep -qF "cannot write: no folder $work/none" "$work/nofolder.err"'
run over detect --images "$work/frames" --camera "$work/cam.json" --target "$board" --out "$work/cam.json"
check "--out equal to --camera: exit 2, camera intact" \
  '[ $code -eq 2 ] && grep -q "is the same file as --camera" "$work/over.err" && cmp -s "$work/cam.json" "$work/cam-copy.json"'
run overimage detect --images "$work/frames/a.pgm" --camera "$work/cam.json" --target "$board" --out "$work/frames/a.pgm"
check "--out equal to an image: exit 2" '[ $code -eq 2 ] && grep -q "is the same file as --images" "$work/overimage.err"'
run every detect --images "$work/frames" --camera "$work/cam.json" --target "$board" --out "$work/out/d.json" --every 0
check "--every 0: exit 2" '[ $code -eq 2 ] && grep -q -- "--every 0: must be 1 or more" "$work/every.err"'
run whole detect --images "$work/frames" --camera "$work/cam.json" --target "$board" --out "$work/out/d.json" --whole-image-every 0
check "--whole-image-every 0: exit 2" '[ $code -eq 2 ] && grep -q -- "--whole-image-every 0: must be 1 or more" "$work/whole.err" && [ ! -e "$work/out/d.json" ]'
run start detect --images "$work/frames" --camera "$work/cam.json" --target "$board" --out "$work/out/d.json" --start 1
check "--start on images: exit 2" '[ $code -eq 2 ] && grep -q -- "--start and --end are for a video" "$work/start.err"'
run noimages detect --camera "$work/cam.json" --target "$board" --out "$work/out/d.json"
check "no --images: exit 2" '[ $code -eq 2 ] && grep -q -- "--images is required" "$work/noimages.err"'

# Flat images (no board) and an undecodable one between them: every frame refused, exit 1.
run refused detect --images "$work/frames" --camera "$work/cam.json" --target "$board" \
  --out "$work/out/d.json" --debug-dir "$work/out/debug"
check "every frame refused: exit 1, each reason on stderr" \
  '[ $code -eq 1 ] && grep -q "no frame is usable: all 3 refused" "$work/refused.err" && grep -qF "  b: cannot decode $work/frames/b.pgm" "$work/refused.err" && grep -q "^  a: " "$work/refused.err" && grep -q "^  c: " "$work/refused.err"'
check "every frame refused: the dataset has them, images relative to it" \
  '[ $(grep -c "\"rejected\"" "$work/out/d.json") -eq 3 ] && grep -q "\"image\": \"../frames/b.pgm\"" "$work/out/d.json" && ! grep -q notes "$work/out/d.json"'
check "--debug-dir: one JSON per frame" \
  '[ -f "$work/out/debug/a.json" ] && [ -f "$work/out/debug/b.json" ] && [ -f "$work/out/debug/c.json" ] && grep -q "\"rejected\":\"cannot decode" "$work/out/debug/b.json"'
run positional detect --camera "$work/cam.json" --target "$board" --out "$work/out/p.json" \
  --images "$work/frames/c.pgm" "$work/frames/a.pgm"
check "paths after the flags, in their order" \
  '[ $code -eq 1 ] && [ $(grep -c "\"id\"" "$work/out/p.json") -eq 2 ] && [ "$(grep -o "\"id\": \"[a-z]\"" "$work/out/p.json" | tr -d "\n")" = "\"id\": \"c\"\"id\": \"a\"" ]'
# A 16-bit image (PGM of maxval 65535) is read, not refused as undecodable.
{ printf 'P5\n160 120\n65535\n'; head -c $((160 * 120 * 2)) /dev/zero | tr '\0' '\200'; } >"$work/deep.pgm"
run deep detect --images "$work/deep.pgm" --camera "$work/cam.json" --target "$board" --out "$work/out/deep.json"
check "16-bit image: decoded (refused for want of a board, not as undecodable)" \
  '[ $code -eq 1 ] && grep -q "\"rejected\"" "$work/out/deep.json" && ! grep -q "cannot decode" "$work/out/deep.json" "$work/deep.err"'
run comma detect --camera "$work/cam.json" --target "$board" --out "$work/out/q.json" \
  --images "$work/frames/c.pgm,$work/frames/a.pgm"
check "a comma-separated --images" '[ $code -eq 1 ] && [ $(grep -c "\"id\"" "$work/out/q.json") -eq 2 ]'

# Issue #27.2: --debug-dir over an input. An image camera.pgm beside --camera camera.json with
# the debug folder that folder replaced the camera file (exit 0); the same with the target, and
# a debug file that is --out. Exit 2 naming both, the input intact, nothing written.
mkdir -p "$work/beside"
pgm "$work/beside/camera.pgm" 160 120
pgm "$work/beside/target.pgm" 160 120
pgm "$work/beside/d.pgm" 160 120
cp "$work/cam.json" "$work/beside/camera.json"
cp "$board" "$work/beside/target.json"
run debugcam detect --images "$work/beside/camera.pgm" --camera "$work/beside/camera.json" \
  --target "$board" --out "$work/out/b.json" --debug-dir "$work/beside"
check "--debug-dir's camera.json is --camera: exit 2, the camera intact, nothing written" \
  '[ $code -eq 2 ] && grep -qF -- "--debug-dir $work/beside/camera.json is the same file as --camera $work/beside/camera.json: refusing to write over an input" "$work/debugcam.err" && cmp -s "$work/beside/camera.json" "$work/cam.json" && [ ! -e "$work/out/b.json" ]'
run debugtarget detect --images "$work/beside/target.pgm" --camera "$work/cam.json" \
  --target "$work/beside/target.json" --out "$work/out/b.json" --debug-dir "$work/beside"
check "--debug-dir's target.json is --target: exit 2, the target intact" \
  '[ $code -eq 2 ] && grep -qF -- "is the same file as --target $work/beside/target.json" "$work/debugtarget.err" && cmp -s "$work/beside/target.json" "$board" && [ ! -e "$work/out/b.json" ]'
run debugout detect --images "$work/beside/d.pgm" --camera "$work/cam.json" --target "$board" \
  --out "$work/beside/d.json" --debug-dir "$work/beside"
check "--debug-dir's d.json is --out: exit 2, nothing written" \
  '[ $code -eq 2 ] && grep -qF -- "--debug-dir $work/beside/d.json is the same file as --out $work/beside/d.json, which this run writes too" "$work/debugout.err" && [ ! -e "$work/beside/d.json" ]'

# Issue #27.4: an image bomb (a PNG header of 32000 x 32000: decoded, 3.1 GB, then exit 3 naming
# no file) is refused by its header's size: exit 2, naming the file, nothing written.
{ printf '\211PNG\r\n\032\n\0\0\0\rIHDR\0\0\175\0\0\0\175\0\010\006\0\0\0'; head -c 64 /dev/zero; } >"$work/bomb.png"
run bomb detect --images "$work/frames/a.pgm" "$work/bomb.png" --camera "$work/cam.json" \
  --target "$board" --out "$work/out/bomb.json"
check "a 32000 x 32000 PNG header: exit 2, the file and both sizes, nothing written" \
  '[ $code -eq 2 ] && grep -qF "$work/bomb.png: the image is 32000x32000, the camera'"'"'s ($work/cam.json) is 160x120" "$work/bomb.err" && [ ! -e "$work/out/bomb.json" ]'
# A file name that is not UTF-8: refused before any image is read, named (its byte as \xff).
mkdir -p "$work/latin1"
pgm "$work/latin1/b$(printf '\377').pgm" 160 120
run latin1 detect --images "$work/latin1" --camera "$work/cam.json" --target "$board" \
  --out "$work/out/latin1.json"
check "a file name that is not UTF-8: exit 2, named, nothing written" \
  '[ $code -eq 2 ] && grep -qF "$work/latin1/b\\xff.pgm: the file'"'"'s name is not UTF-8 text" "$work/latin1.err" && [ ! -e "$work/out/latin1.json" ]'
# Markings whose edges collide: the message names the target file, not "<target>".
cat >"$work/touching.json" <<'EOF2'
{"format": "groundcal-target", "version": 1,
 "line_sets": [{"name": "lanes", "offsets": [0.0, 0.1], "marking_width": 0.1}]}
EOF2
run touching detect --images "$work/frames/a.pgm" --camera "$work/cam.json" \
  --target "$work/touching.json" --out "$work/out/touching.json"
check "markings that touch: exit 2, the target file named" \
  '[ $code -eq 2 ] && grep -qF "$work/touching.json: line_sets[0]" "$work/touching.err" && ! grep -qF "<target>" "$work/touching.err"'

# A video (tests/data/video/grey-ramp.avi: 30 flat frames, 64 x 48, 10 fps, MJPG, written by
# cv::VideoWriter): frames by --every/--start/--end with their time and VIDEO#k; cut short: exit 2.
printf '%s\n' '{"width": 64, "height": 48, "fx": 50.0, "fy": 50.0, "cx": 31.5, "cy": 23.5,' \
  ' "distortion": [0.0, 0.0, 0.0, 0.0, 0.0]}' >"$work/cam64.json"
cp "$src/tests/data/video/grey-ramp.avi" "$work/ramp.avi"
run video detect --images "$work/ramp.avi" --camera "$work/cam64.json" --target "$board" \
  --out "$work/out/v.json" --every 4 --start 0.5 --end 2
check "video: frames 5, 9, 13, 17 with their times and VIDEO#k (refused: no board)" \
  '[ $code -eq 1 ] && [ $(grep -c "\"id\"" "$work/out/v.json") -eq 4 ] && grep -q "{\"id\": \"000013\", \"time\": 1.3, \"image\": \"../ramp.avi#13\"" "$work/out/v.json"'
cp "$work/ramp.avi" "$work/cut.avi"
truncate -s $(($(stat -c %s "$work/ramp.avi") * 3 / 4)) "$work/cut.avi"
run cut detect --images "$work/cut.avi" --camera "$work/cam64.json" --target "$board" \
  --out "$work/out/cut.json" --debug-dir "$work/out/cut-debug"
check "video cut short: exit 2, where it ended, nothing written" \
  '[ $code -eq 2 ] && grep -q "cut.avi: the video ended at frame [0-9]* (.* s), its container says 30 frames" "$work/cut.err" && [ ! -e "$work/out/cut.json" ] && [ ! -e "$work/out/cut-debug" ]'
run late detect --images "$work/ramp.avi" --camera "$work/cam64.json" --target "$board" \
  --out "$work/out/late.json" --start 4
check "video: --start after its end: exit 2" \
  '[ $code -eq 2 ] && grep -q "ramp.avi: the video ends before --start 4 s: 30 frames at 10 fps (3 s)" "$work/late.err"'

# The shipped rendered road, three frames: after the first, each frame is searched in bands
# around the last one's lines ("search": "bands" in --debug-dir, no segments); with
# --whole-image-every 1 every frame is searched whole, with its segments; the same lines found.
sed -e 's/"frames": 4/"frames": 3/' "$src/datasets/scenarios/render_road.json" >"$work/road.json"
run road_render render --scenario "$work/road.json" --out "$work/road"
check "the rendered road: three frames" '[ $code -eq 0 ] && [ -f "$work/road/000002.jpg" ] && [ ! -e "$work/road/000003.jpg" ]'
road_target="$src/datasets/targets/render_road.json"
run bands detect --images "$work/road" --camera "$work/road/camera.json" --target "$road_target" \
  --out "$work/bands.json" --debug-dir "$work/bands-debug" --quiet
check "road: frames 000001 and 000002 searched in bands, 000000 whole" \
  '[ $code -eq 0 ] && grep -q "\"search\":\"image\"" "$work/bands-debug/000000.json" && grep -q "\"search\":\"bands\"" "$work/bands-debug/000001.json" && grep -q "\"search\":\"bands\"" "$work/bands-debug/000002.json" && grep -q "\"segments\":\[\]" "$work/bands-debug/000002.json" && ! grep -q "\"segments\":\[\]" "$work/bands-debug/000000.json"'
run whole1 detect --images "$work/road" --camera "$work/road/camera.json" --target "$road_target" \
  --out "$work/whole.json" --debug-dir "$work/whole-debug" --whole-image-every 1 --quiet
check "road, --whole-image-every 1: every frame searched whole" \
  '[ $code -eq 0 ] && [ $(grep -l "\"search\":\"image\"" "$work/whole-debug"/*.json | wc -l) -eq 3 ] && ! grep -q "\"segments\":\[\]" "$work/whole-debug/000002.json"'
check "road: the same lines found in bands as in the whole image" \
  '[ "$(grep -o "\"index\": [0-9]*" "$work/bands.json")" = "$(grep -o "\"index\": [0-9]*" "$work/whole.json")" ] && [ $(grep -c "\"index\"" "$work/bands.json") -eq 24 ]'

# opencv-doc's chessboard photographs (640 x 480, 9 x 6 inner corners, 25 mm).
data=/usr/share/doc/opencv-doc/examples/data
if [ -f "$data/left01.jpg" ] && [ -f "$data/left_intrinsics.yml" ]; then
  mkdir -p "$work/photos"
  cp "$data"/left0[1-4].jpg "$work/photos/"
  echo "truncated" >"$work/photos/left02b.jpg"  # undecodable, in the middle
  run photos detect --images "$work/photos" --camera "$data/left_intrinsics.yml" --target "$board" \
    --out "$work/photos.json" --debug-dir "$work/photos-debug"
  check "opencv-doc photographs: exit 0, the undecodable one refused, the others found" \
    '[ $code -eq 0 ] && [ $(grep -c "\"id\"" "$work/photos.json") -eq 5 ] && [ $(grep -c "\"rejected\"" "$work/photos.json") -eq 1 ] && grep -q "\"image\": \"photos/left03.jpg\"" "$work/photos.json"'
  check "opencv-doc photographs: --debug-dir with the lines' points" \
    '[ $(ls "$work/photos-debug" | wc -l) -eq 5 ] && grep -q "\"points\"" "$work/photos-debug/left01.json"'
  check "no progress bar when stderr is not a terminal" '! grep -q "frames/s" "$work/photos.err"'
  if command -v script >/dev/null; then
    # On a terminal (script's pseudo-terminal): the bar, ending at 5/5; with --quiet none.
    tty_run() {
      script -qec "$(printf '%q ' "$cli" detect --images "$work/photos" --camera "$data/left_intrinsics.yml" --target "$board" "$@")" /dev/null >"$work/tty.out" 2>&1 || true
    }
    started=$(date +%s%N)
    tty_run --out "$work/tty.json"
    took_ms=$((($(date +%s%N) - started) / 1000000))
    if [ "$took_ms" -ge 1500 ]; then  # the bar shows after 1 s
      check "progress bar on a terminal: frames of the total, frames per second, time left" \
        'tr "\r" "\n" <"$work/tty.out" | grep -q "^detect \[#*\] 5/5 frames, [0-9.]* frames/s, 0 s left"'
    else
      echo "SKIPPED: the progress bar (the run took $took_ms ms, under the bar's 1 s)"
    fi
    tty_run --out "$work/tty.json" --quiet
    check "--quiet: no progress bar" '! grep -q "frames/s" "$work/tty.out" && grep -q "detected the target in 4 of 5" "$work/tty.out"'
  else
    echo "SKIPPED: the progress bar on a terminal (no script(1))"
  fi
  run solve solve --dataset "$work/photos.json" --out "$work/photos-result.json"
  # The undecodable image is a `rejected` frame, which solve leaves out (and says so).
  check "solve reads detect's dataset: the four photographs solved, the rejected frame left out" \
    '[ $code -eq 0 ] && [ $(grep -c "\"status\": \"ok\"" "$work/photos-result.json") -eq 4 ] && ! grep -q "\"status\": \"error\"" "$work/photos-result.json" && grep -q "1 of 5 frames are marked rejected" "$work/solve.err"'
  run glob detect --images "$data/left1*.jpg" --camera "$data/left_intrinsics.yml" --target "$board" \
    --out "$work/glob.json" --quiet
  check "opencv-doc photographs by a glob: left11 ... left14" \
    '[ $code -eq 0 ] && [ $(grep -c "\"id\": \"left1[1-4]\"" "$work/glob.json") -eq 4 ]'
else
  echo "SKIPPED: the opencv-doc photographs ($data/left01.jpg, left_intrinsics.yml) are not installed"
fi

finish detect_cli_test
