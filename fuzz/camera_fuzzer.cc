// Fuzz harness: camera files: OpenCV's (ReadOpenCvIntrinsics, YAML, XML or JSON through
// cv::FileStorage), then any format (ReadCameraFile: also ROS camera_info YAML and a dataset's
// camera object as JSON, told by content). The reader takes a path, so each input is written to a
// file in a temporary folder of this process (under /dev/shm when there is one: no disk traffic).
// Intrinsics it accepts must be finite and pass CameraIntrinsics::Check.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "fuzz_common.h"
#include "groundcal/camera.h"
#include "groundcal/error.h"

namespace {

namespace fs = std::filesystem;

// The process's own folder, removed at exit.
const fs::path& ScratchFolder() {
  static const fs::path folder = [] {
    std::error_code error;
    fs::path base = "/dev/shm";
    if (!fs::is_directory(base, error) || access(base.c_str(), W_OK) != 0) {
      base = fs::temp_directory_path();
    }
    fs::path path = base / ("groundcal-fuzz-camera-" + std::to_string(getpid()));
    fs::create_directories(path);
    std::atexit([] {
      std::error_code ignored;
      fs::remove_all(ScratchFolder(), ignored);
    });
    return path;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace groundcal;
  // The extension does not decide the format when OpenCV reads (the content does), except
  // for ".gz", which is not fuzzed here.
  const fs::path path = ScratchFolder() / "camera.yml";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) fuzz::Fail("cannot write " + path.string());
  }
  for (const bool any_format : {false, true}) {
    const char* reader = any_format ? "ReadCameraFile" : "ReadOpenCvIntrinsics";
    fuzz::ExpectOnlyGroundcalErrors(reader, [&] {
      const CameraIntrinsics camera =
          any_format ? ReadCameraFile(path.string()) : ReadOpenCvIntrinsics(path.string());
      for (const double v : {camera.fx, camera.fy, camera.cx, camera.cy}) {
        if (!std::isfinite(v))
          fuzz::Fail(std::string(reader) + " accepted a number that is not finite");
      }
      for (const double d : camera.distortion) {
        if (!std::isfinite(d))
          fuzz::Fail(std::string(reader) + " accepted a distortion that is not finite");
      }
      try {
        camera.Check();
      } catch (const Error& e) {
        fuzz::Fail(std::string(reader) + " accepted intrinsics that Check refuses: " + e.what());
      }
    });
  }
  return 0;
}
