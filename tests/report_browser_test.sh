#!/usr/bin/env bash
# The report of calibrate (report.html) opens in a real browser: headless Chromium (Debian's
# chromium, which scripts/setup installs) loads it from the folder, with no server, finds no
# console message (the page logs each image that did not load) and every image loaded; a copy
# with a picture removed is caught; a screenshot is kept as BUILD/report_screenshot.png. The
# report verb writes the same from a dataset and a result. Skipped (exit 77), saying so, without
# chromium.
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
build=$3
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ]; then
  echo "chromium is not installed: the report's browser test is skipped"
  exit 77
fi
# open PAGE NAME: the page's DOM after its scripts ran into $work/NAME.dom, the console into
# $work/NAME.console.
open_page() {
  timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage \
    --no-first-run --user-data-dir="$work/profile" --enable-logging=stderr --v=0 \
    --virtual-time-budget=5000 --dump-dom "file://$1" >"$work/$2.dom" 2>"$work/$2.log" || true
  grep "CONSOLE" "$work/$2.log" >"$work/$2.console" || true
}

# A browser that cannot show a page here at all (no display libraries, a container it cannot
# start in) is no finding about the report: said, and skipped.
printf '<!DOCTYPE html><html><body><p id="p">ok</p></body></html>\n' >"$work/probe.html"
open_page "$work/probe.html" probe
if ! grep -q '<p id="p">ok</p>' "$work/probe.dom"; then
  echo "chromium cannot show a page here ($(head -c 300 "$work/probe.log")): skipped"
  exit 77
fi

"$cli" render --scenario "$src/datasets/scenarios/render_road.json" --out "$work/road" 2>/dev/null
"$cli" calibrate --images "$work/road" --camera "$work/road/camera.json" \
  --target "$src/datasets/targets/render_road.json" --out "$work/cal" --quiet >"$work/cal.out"
check "calibrate says where the report is" 'grep -q "^report: .*/cal/report.html" "$work/cal.out"'
check "the report, its markdown and its plots" '[ -s "$work/cal/report.html" ] && [ -s "$work/cal/report.md" ] && [ -s "$work/cal/plots/pose.png" ] && [ -s "$work/cal/plots/residuals.png" ]'
check "the answer first" 'grep -q "<h1>Camera to ground</h1>" "$work/cal/report.html" && grep -q "^| pitch | -5.99" "$work/cal/report.md"'

open_page "$work/cal/report.html" report
check "the page loads" 'grep -q "<body data-images=" "$work/report.dom"'
check "every image loaded (2 plots, 4 overlays)" 'grep -q "<body data-images=\"6\" data-missing=\"0\">" "$work/report.dom"'
check "no console message" '[ ! -s "$work/report.console" ]'
timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage \
  --no-first-run --user-data-dir="$work/profile" --window-size=1280,2400 --virtual-time-budget=5000 \
  --screenshot="$build/report_screenshot.png" "file://$work/cal/report.html" >/dev/null 2>&1 || true
check "a screenshot" '[ -s "$build/report_screenshot.png" ]'

cp -r "$work/cal" "$work/broken"
rm "$work/broken/overlays/000002.png"
open_page "$work/broken/report.html" broken
check "a missing picture is caught" 'grep -q "data-missing=\"1\"" "$work/broken.dom" && grep -q "missing image: overlays/000002.png" "$work/broken.console"'

"$cli" report --dataset "$work/cal/dataset.json" --result "$work/cal/refined.json" \
  --out "$work/rep" --quiet >"$work/rep.out"
check "report writes the page, its pictures and plots" '[ -s "$work/rep/report.html" ] && [ -s "$work/rep/overlays/000000.png" ] && [ -s "$work/rep/bev/000003.png" ] && [ -s "$work/rep/plots/pose.png" ]'
open_page "$work/rep/report.html" rep
check "and it loads whole" 'grep -q "data-missing=\"0\"" "$work/rep.dom" && [ ! -s "$work/rep.console" ]'
finish report_browser
