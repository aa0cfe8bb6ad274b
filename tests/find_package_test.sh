#!/usr/bin/env bash
# Installs the built library into a temporary prefix and builds tests/consumer against it with
# find_package(groundcal), then runs it.  Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
src=$2
build=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
# A library built with the sanitizers (scripts/test --sanitize) needs them in the consumer too.
flags=()
if grep -q "^GROUNDCAL_SANITIZE:BOOL=ON" "$build/CMakeCache.txt" 2>/dev/null; then
  flags=(-DCMAKE_CXX_FLAGS="-fsanitize=address,undefined"
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined")
fi
cmake -S "$src/tests/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release "${flags[@]}" >/dev/null
cmake --build "$work/consumer" >/dev/null
"$work/consumer/consumer"
echo "find_package(groundcal): 1 passed, 0 failed"
