#!/usr/bin/env bash
# SIGTERM, SIGINT and SIGHUP end a run without leaving its hidden temporaries behind
# (output_file.h: `.NAME.tmp-PID-XXXXXX`): `simulate` writing a file and `render` writing a
# folder are signalled once their temporary is there, and must end by that signal (exit 128 + N,
# as without a handler) with no temporary and no destination left. (SIGKILL cannot be caught:
# kill_test.sh covers it.)
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"

# Long runs, ended as soon as their temporary appears: a simulation of many frames, written
# frame by frame, and a rendering of many images.
sed -e 's/"frames": 20,/"frames": 1000000,/' "$src/datasets/scenarios/floor_grid.json" >"$work/long.json"
sed -e 's/"frames": 2,/"frames": 500,/' "$src/datasets/scenarios/render_board.json" >"$work/board.json"

# signalled NAME SIGNAL VERB ARGS...: runs VERB in $work/NAME/, sends SIGNAL once a hidden
# temporary is there (within 20 s), and sets $code, $seen (whether the temporary appeared) and
# $left (what is in the folder afterwards).
signalled() {
  local name=$1 signal=$2
  shift 2
  mkdir "$work/$name"
  set +e -m  # job control: a background job that does not ignore SIGINT
  (cd "$work/$name" && exec "$cli" "$@" 2>/dev/null) &
  local pid=$! k
  seen=no
  for k in $(seq 200); do
    if [ -n "$(ls -A "$work/$name")" ]; then seen=yes; break; fi
    sleep 0.1
  done
  kill -s "$signal" "$pid"
  wait "$pid"
  code=$?
  set -e +m
  left=$(ls -A "$work/$name")
}

cli=$(cd "$(dirname "$cli")" && pwd)/$(basename "$cli")
for signal in TERM INT HUP; do
  number=$(kill -l "$signal")
  signalled "simulate_$signal" "$signal" simulate --scenario "$work/long.json" --out d.json
  check "simulate, SIG$signal: the temporary appeared, then ended by the signal (exit $code), nothing left ($left)" \
    '[ $seen = yes ] && [ $code -eq $((128 + number)) ] && [ -z "$left" ]'
done
signalled render_TERM TERM render --scenario "$work/board.json" --out pictures
check "render, SIGTERM: the temporary folder appeared, then ended by the signal (exit $code), nothing left ($left)" \
  '[ $seen = yes ] && [ $code -eq 143 ] && [ -z "$left" ]'

finish signal_cleanup
