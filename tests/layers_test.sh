#!/usr/bin/env bash
# The arrows between the layers (docs/architecture.md), checked on the includes: what a layer's
# sources may not include. The linker checks the symbols (tests/CMakeLists.txt links each
# module's tests with its layer alone); this catches a header-only reach, such as geometry code
# including a Ceres header. Usage: layers_test.sh CLI SOURCE_DIR BUILD_DIR
set -uo pipefail
src=$2
failures=0
passes=0
# forbid FOLDER PATTERN WHY: no file under FOLDER may include a header matching PATTERN.
forbid() {
  local folder=$1 pattern=$2 why=$3 hits
  hits=$(grep -rnE "^#include [<\"]($pattern)" "$src/$folder" --include='*.h' --include='*.cc' || true)
  if [ -n "$hits" ]; then
    echo "FAIL: $folder includes $pattern ($why):"
    echo "$hits"
    failures=$((failures + 1))
  else
    echo "ok: $folder does not include $pattern"
    passes=$((passes + 1))
  fi
}
forbid include/groundcal 'ceres/|nlohmann/|opencv2/|gflags/|glog/' 'the public headers are Eigen and the standard library only'
forbid src/core 'ceres/|nlohmann/|gflags/|glog/|json_reader\.h|[a-z_]*residuals\.h|pose_models\.h|opencv2/(imgcodecs|highgui|videoio)' 'geometry knows nothing of Ceres, JSON, files or the front ends'
forbid src/io 'ceres/|[a-z_]*residuals\.h|pose_models\.h|gflags/' 'formats read and write; they do not solve'
forbid src/sim 'ceres/|[a-z_]*residuals\.h|pose_models\.h|gflags/' 'the simulator makes data; it does not solve'
forbid src/baselines 'ceres/|nlohmann/|json_reader\.h|gflags/' 'the OpenCV baselines use calib3d and the geometry'
forbid src/image 'ceres/|nlohmann/|json_reader\.h|gflags/|[a-z_]*residuals\.h|pose_models\.h' 'the image layer finds markings on the geometry alone'
forbid src/eval 'ceres/|nlohmann/|json_reader\.h|gflags/|opencv2/' 'evaluation joins results to truth and writes tables'
forbid problems 'nlohmann/|json_reader\.h|opencv2/|gflags/' 'the Ceres side builds problems on the geometry'
# And nothing in the library reaches into the front ends.
for folder in src problems include; do
  forbid "$folder" '\.\./tools/|\.\./benchmarks/|tools/|benchmarks/' 'the library does not use its front ends'
done
echo "$passes passed, $failures failed"
[ "$failures" -eq 0 ]
