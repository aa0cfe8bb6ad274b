#!/usr/bin/env bash
# Out of memory is an error like another: `solve` and `refine` reading a dataset too large for
# the memory they are given (ulimit -v) end with "out of memory" and exit 3, and leave no output,
# at every limit between the least the program needs to start and the first limit at which the
# run succeeds. Before the readers freed their partial documents without allocating
# (internal::ReleaseWithoutAllocating), half the limits below success ended in std::terminate
# (exit 134) on this dataset: 5 of 10 for solve, 5 of 14 for refine (scanned every 6 MB).
# Skipped (exit 77) under the sanitizers, which reserve terabytes of address space.
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
# (The libraries are read first: `ldd | grep -q` fails under pipefail when grep stops early.)
libraries=$(ldd "$cli")
if grep -q 'libasan\|libubsan' <<<"$libraries"; then
  echo "out_of_memory_test: skipped: the sanitizers' shadow memory does not fit under ulimit -v"
  exit 77
fi

# One frame of the minimal dataset whose first line has 200 000 points on it (4.4 MB).
awk 'BEGIN {
  printf "{\"format\": \"groundcal-dataset\", \"version\": 1, \"camera\": {\"width\": 640, "
  printf "\"height\": 480, \"fx\": 480.0, \"fy\": 480.0, \"cx\": 320.0, \"cy\": 240.0}, "
  printf "\"line_sets\": [{\"name\": \"lanes\", \"offsets\": [-1.22, 0.0, 1.22]}], "
  printf "\"frames\": [{\"id\": \"0\", \"lines\": [{\"set\": \"lanes\", \"index\": 0, \"points\": ["
  for (i = 0; i < 200000; i++) {
    t = i / 200000
    printf "%s[%.4f, %.4f]", (i ? ", " : ""), 568.9759 - t * 188.4527, 249.6417 - t * 73.7145
  }
  printf "]}, {\"set\": \"lanes\", \"index\": 1, \"points\": [[375.4864, 250.6678], "
  printf "[356.7757, 213.2697], [346.0332, 191.7980], [338.2614, 176.2642]]}, "
  printf "{\"set\": \"lanes\", \"index\": 2, \"points\": [[184.6365, 251.6798], "
  printf "[240.5271, 214.0421], [272.7518, 192.3414], [296.1270, 176.6001]]}]}]}\n"
}' >"$work/big.json"

# $1 verb, $2 dataset, $3 limit (kB): prints the exit code; stderr in $work/err.
run_limited() {
  local rc=0
  (ulimit -v "$3" && exec "$cli" "$1" --dataset "$2" --out "$work/out/result.json") \
    >/dev/null 2>"$work/err" || rc=$?
  echo "$rc"
}

for verb in solve refine; do
  # The least memory the verb needs to start and solve the minimal dataset.
  mkdir -p "$work/out"
  start=0
  for limit in $(seq 20000 4000 2000000); do
    if [ "$(run_limited "$verb" "$src/tests/data/good/minimal.json" "$limit")" = 0 ]; then
      start=$limit
      break
    fi
  done
  check "$verb: runs on the minimal dataset under some limit" "[ $start -gt 0 ]"
  rm -rf "$work/out"
  mkdir -p "$work/out"
  out_of_memory=0
  bad=""
  succeeded=0
  for limit in $(seq "$start" 6000 2000000); do
    rc=$(run_limited "$verb" "$work/big.json" "$limit")
    if [ "$rc" = 0 ]; then
      succeeded=$limit
      break
    fi
    if [ "$rc" = 3 ] && grep -q "out of memory" "$work/err" &&
      [ -z "$(ls -A "$work/out")" ]; then
      out_of_memory=$((out_of_memory + 1))
    else
      bad+=" ${limit}kB:exit$rc:$(head -c 80 "$work/err" | tr '\n' ' ')"
      rm -rf "$work/out" && mkdir -p "$work/out"
    fi
  done
  echo "$verb: from ${start} kB: out of memory (exit 3) at $out_of_memory limits, succeeded at" \
    "${succeeded} kB"
  check "$verb: every limit below success ends in 'out of memory', exit 3, no output:$bad" \
    "[ -z \"$bad\" ]"
  check "$verb: succeeds under some limit" "[ $succeeded -gt 0 ]"
  check "$verb: the out-of-memory path was exercised (at least 3 limits)" "[ $out_of_memory -ge 3 ]"
done
finish out_of_memory_test
