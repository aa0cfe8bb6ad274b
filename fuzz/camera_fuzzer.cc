// Fuzz harness: camera files: OpenCV's (ReadOpenCvIntrinsics, YAML, XML or JSON through
// cv::FileStorage), then any format (ReadCameraFile: also ROS camera_info YAML and a dataset's
// camera object as JSON, told by content). The reader takes a path, so each input is written to a
// file in a temporary folder of this process (under /dev/shm when there is one: no disk traffic).
// Intrinsics it accepts must be finite and pass CameraIntrinsics::Check; where both readers accept
// a file they must read the same camera (bit for bit: the file is one camera, whichever reader
// reads it); and the camera must take pixels through its distortion model both ways (the image's
// corners and centre: UndistortPixels, DistortPixels) throwing nothing but groundcal::Error, the
// principal point distorting to a finite pixel.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fuzz_common.h"
#include "groundcal/camera.h"
#include "groundcal/error.h"

namespace {

bool Same(const groundcal::CameraIntrinsics& a, const groundcal::CameraIntrinsics& b) {
  const auto same = [](double x, double y) { return x == y && std::signbit(x) == std::signbit(y); };
  if (a.width != b.width || a.height != b.height || !same(a.fx, b.fx) || !same(a.fy, b.fy) ||
      !same(a.cx, b.cx) || !same(a.cy, b.cy) || a.distortion.size() != b.distortion.size()) {
    return false;
  }
  for (std::size_t k = 0; k < a.distortion.size(); ++k) {
    if (!same(a.distortion[k], b.distortion[k])) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace groundcal;
  // The extension does not decide the format when OpenCV reads (the content does), except
  // for ".gz", which is not fuzzed here.
  const std::string path = fuzz::WriteScratchFile("camera.yml", data, size);
  std::optional<CameraIntrinsics> read[2];
  for (const bool any_format : {false, true}) {
    const char* reader = any_format ? "ReadCameraFile" : "ReadOpenCvIntrinsics";
    fuzz::ExpectOnlyGroundcalErrors(reader, [&] {
      const CameraIntrinsics camera =
          any_format ? ReadCameraFile(path) : ReadOpenCvIntrinsics(path);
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
      read[any_format] = camera;
    });
  }
  if (read[0] && read[1] && !Same(*read[0], *read[1]))
    fuzz::Fail("ReadOpenCvIntrinsics and ReadCameraFile read the file as different cameras");
  for (const auto& camera : read) {
    if (!camera) continue;
    fuzz::ExpectOnlyGroundcalErrors("the camera's distortion model", [&] {
      const double w = camera->width, h = camera->height;
      const std::vector<Eigen::Vector2d> pixels = {
          {0.0, 0.0}, {w - 1, 0.0}, {0.0, h - 1}, {w - 1, h - 1}, {0.5 * w, 0.5 * h}};
      const std::vector<Eigen::Vector2d> ideal = UndistortPixels(*camera, pixels);
      if (ideal.size() != pixels.size()) fuzz::Fail("UndistortPixels: not a pixel per pixel");
      if (DistortPixels(*camera, ideal).size() != pixels.size())
        fuzz::Fail("DistortPixels: not a pixel per pixel");
      const Eigen::Vector2d centre = DistortPixel(*camera, {camera->cx, camera->cy});
      if (!centre.allFinite()) fuzz::Fail("DistortPixel: the principal point is not finite");
    });
  }
  return 0;
}
