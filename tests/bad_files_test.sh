#!/usr/bin/env bash
# Runs `groundcal solve` on every malformed dataset in tests/data/bad/ and checks that it exits
# with 2 (bad input) and that its stderr names the file and contains the substring (the JSON
# path of the problem) listed in tests/data/bad/expected.tsv; and that the good file
# tests/data/good/minimal.json is not refused as bad input (exit 0 or 1).
#
# Usage: bash bad_files_test.sh <path-to-groundcal-cli> <source-dir> <build-dir>
set -u

if [ $# -lt 2 ]; then
  echo "usage: $0 <groundcal-cli> <source-dir> [<build-dir>]" >&2
  exit 2
fi
cli=$1
source_dir=$2
bad_dir=$source_dir/tests/data/bad
good_file=$source_dir/tests/data/good/minimal.json
expected=$bad_dir/expected.tsv

work=$(mktemp -d "${TMPDIR:-/tmp}/groundcal_bad_files.XXXXXX")
trap 'rm -rf "$work"' EXIT

passed=0
failed=0
fail() {
  echo "FAIL $1: $2"
  failed=$((failed + 1))
}

# Runs the CLI on one dataset; sets rc and leaves stderr in $work/stderr.
run_solve() {
  rm -f "$work/r.json"
  if command -v timeout > /dev/null; then
    timeout 120 "$cli" solve --dataset "$1" --out "$work/r.json" > "$work/stdout" 2> "$work/stderr"
  else
    "$cli" solve --dataset "$1" --out "$work/r.json" > "$work/stdout" 2> "$work/stderr"
  fi
  rc=$?
}

if [ ! -x "$cli" ]; then
  echo "FAIL: $cli is not an executable"
  echo "0 passed, 1 failed"
  exit 1
fi
if [ ! -f "$expected" ]; then
  echo "FAIL: $expected is missing"
  echo "0 passed, 1 failed"
  exit 1
fi

# Every file in bad/ must have an expectation, so that none is silently skipped.
for file in "$bad_dir"/*.json; do
  name=$(basename "$file")
  if ! cut -f1 "$expected" | grep -qxF -- "$name"; then
    fail "$name" "not listed in expected.tsv"
  fi
done

while IFS=$'\t' read -r name substring || [ -n "$name" ]; do
  [ -z "$name" ] && continue
  case $name in \#*) continue ;; esac
  file=$bad_dir/$name
  if [ ! -f "$file" ]; then
    fail "$name" "listed in expected.tsv but missing"
    continue
  fi
  if [ -z "$substring" ]; then
    fail "$name" "no expected substring in expected.tsv"
    continue
  fi
  run_solve "$file"
  if [ "$rc" -ne 2 ]; then
    fail "$name" "exit code $rc, expected 2; stderr: $(head -c 400 "$work/stderr")"
  elif ! grep -qF -- "$substring" "$work/stderr"; then
    fail "$name" "stderr does not contain \"$substring\"; stderr: $(head -c 400 "$work/stderr")"
  elif ! grep -qF -- "$name" "$work/stderr"; then
    fail "$name" "stderr does not name the file; stderr: $(head -c 400 "$work/stderr")"
  else
    passed=$((passed + 1))
  fi
done < "$expected"

run_solve "$good_file"
if [ "$rc" -eq 0 ] || [ "$rc" -eq 1 ]; then
  passed=$((passed + 1))
else
  fail "good/minimal.json" "exit code $rc, expected 0 or 1; stderr: $(head -c 400 "$work/stderr")"
fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
