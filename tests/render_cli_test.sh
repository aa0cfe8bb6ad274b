#!/usr/bin/env bash
# groundcal render: a scenario to a folder of images and a dataset with truth and `image` in
# every frame and no lines (solve then reports every frame failed: no lines); the same bytes
# twice; exit 2 for a bad scenario (its JSON path), an unwritable --out and --out equal to the
# scenario, or a file of --out that is the scenario, with nothing written.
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

# A small version of the shipped floor grid: 2 frames, 160 x 120.
sed -e 's/"frames": 4/"frames": 2/' -e 's/"width": 640, "height": 480, "fx": 500.0, "fy": 500.0, "cx": 319.5, "cy": 239.5/"width": 160, "height": 120, "fx": 125.0, "fy": 125.0, "cx": 79.5, "cy": 59.5/' \
  "$src/datasets/scenarios/render_floor_grid.json" >"$work/grid.json"
check "the scenario was made small" 'grep -q "\"width\": 160" "$work/grid.json" && grep -q "\"frames\": 2" "$work/grid.json"'

run render render --scenario "$work/grid.json" --out "$work/a"
check "render: exit 0" '[ $code -eq 0 ]'
check "render: two PNG images, the dataset and the camera" \
  '[ -f "$work/a/000000.png" ] && [ -f "$work/a/000001.png" ] && [ -f "$work/a/dataset.json" ] && [ -f "$work/a/camera.json" ] && [ $(ls "$work/a" | wc -l) -eq 4 ]'
check "render: PNG signature" '[ "$(head -c 4 "$work/a/000000.png" | tail -c 3)" = "PNG" ]'
check "render: frames with image and truth, no lines" \
  'grep -q "\"image\": \"000001.png\"" "$work/a/dataset.json" && grep -q "\"truth\"" "$work/a/dataset.json" && ! grep -q "\"lines\"" "$work/a/dataset.json"'

run render_again render --scenario "$work/grid.json" --out "$work/b"
check "render twice: the same bytes" '[ $code -eq 0 ] && diff -r "$work/a" "$work/b" >/dev/null'

run solve solve --dataset "$work/a/dataset.json" --out "$work/r.json"
check "solve on the rendered dataset: exit 1, no lines" '[ $code -eq 1 ] && grep -q "no lines" "$work/r.json"'

# Bad scenario: exit 2 with the JSON path, nothing written.
sed -e 's/"blur_sigma": 0.6/"blur_sigm": 0.6/' "$work/grid.json" >"$work/bad.json"
run bad render --scenario "$work/bad.json" --out "$work/c"
check "bad scenario: exit 2, the path of the key" \
  '[ $code -eq 2 ] && grep -q "bad.json: appearance.blur_sigm: unknown key" "$work/bad.err" && [ ! -e "$work/c" ]'
run missing render --scenario "$work/none.json" --out "$work/c"
check "missing scenario: exit 2" '[ $code -eq 2 ] && [ ! -e "$work/c" ]'
sed -e 's/"appearance": {/"x-appearance": {/' "$work/grid.json" >"$work/plain.json"
run plain render --scenario "$work/plain.json" --out "$work/c"
check "scenario without appearance: exit 2" '[ $code -eq 2 ] && grep -q "appearance: missing" "$work/plain.err" && [ ! -e "$work/c" ]'

# Unwritable output: a folder under a regular file.
touch "$work/file"
run unwritable render --scenario "$work/grid.json" --out "$work/file/out"
check "unwritable --out: exit 2" '[ $code -eq 2 ]'
run over render --scenario "$work/grid.json" --out "$work/grid.json"
check "--out equal to the scenario: exit 2, scenario intact" \
  '[ $code -eq 2 ] && grep -q -- "--out" "$work/over.err" && grep -q "render_floor_grid" "$work/grid.json"'
# Issue #27.2: a file the folder gets that is the scenario (kept as DIR/dataset.json, or as
# DIR/camera.json), when DIR is rendered again: exit 2, the scenario intact, nothing written.
mkdir -p "$work/again"
cp "$work/grid.json" "$work/again/dataset.json"
run again render --scenario "$work/again/dataset.json" --out "$work/again"
check "--out's dataset.json is the scenario: exit 2, intact, nothing written" \
  '[ $code -eq 2 ] && grep -qF -- "--out $work/again/dataset.json is the same file as --scenario" "$work/again.err" && cmp -s "$work/again/dataset.json" "$work/grid.json" && [ $(ls -A "$work/again" | wc -l) -eq 1 ]'
mv "$work/again/dataset.json" "$work/again/camera.json"
run again2 render --scenario "$work/again/camera.json" --out "$work/again"
check "--out's camera.json is the scenario: exit 2, intact" \
  '[ $code -eq 2 ] && grep -qF "is the same file as --scenario $work/again/camera.json" "$work/again2.err" && cmp -s "$work/again/camera.json" "$work/grid.json"'
run noflag render --out "$work/c"
check "no --scenario: exit 2" '[ $code -eq 2 ] && grep -q -- "--scenario is required" "$work/noflag.err"'

finish render_cli_test
