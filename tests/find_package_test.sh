#!/usr/bin/env bash
# Installs the built library into a temporary prefix and builds tests/consumer against it with
# find_package(groundcal), then runs it; and, where the build has the Python module, imports the
# installed package from the prefix.  Arguments: <groundcal cli> <source dir> <build dir>.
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
passed=1
python_dir=$(sed -n 's/^GROUNDCAL_PYTHON_INSTALL_DIR:PATH=//p' "$build/CMakeCache.txt")
python=$(sed -n 's/^Python3_EXECUTABLE:[A-Z]*=//p' "$build/CMakeCache.txt")
if [ -n "$python_dir" ] && [ -n "$python" ]; then
  case "$python_dir" in /*) ;; *) python_dir="$work/prefix/$python_dir" ;; esac
  # A sanitized module in Debian's uninstrumented interpreter: ASan's runtime loaded first, with
  # libstdc++, and the interpreter's own allocations at exit not counted (python/CMakeLists.txt's
  # python_lifetimes_asan does the same).
  run=(env)
  if [ ${#flags[@]} -gt 0 ]; then
    cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")
    run=(env "LD_PRELOAD=$("$cxx" -print-file-name=libasan.so):$("$cxx" -print-file-name=libstdc++.so)"
      ASAN_OPTIONS=detect_leaks=0)
  fi
  PYTHONPATH="$python_dir" "${run[@]}" "$python" -c "
import groundcal, sys
assert groundcal.__file__.startswith('$python_dir/groundcal/'), groundcal.__file__
assert groundcal.GroundPose(height=1.0).height == 1.0
print('installed Python module', groundcal.__version__, 'in', '$python_dir')"
  passed=2
fi
echo "find_package(groundcal): $passed passed, 0 failed"
