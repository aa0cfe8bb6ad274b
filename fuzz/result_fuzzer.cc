// Fuzz harness: the result reader (ReadResult from a string stream) and the pictures of what it
// accepts. A result it accepts must hold finite numbers only and must write and read back to the
// same bytes; then the poses of its first frames are drawn as overlay and bev draw them
// (DrawOverlay, BirdsEyeView) on a small photo of a fixed camera, with two line sets and a
// detected frame: whatever pose the reader lets through draws in bounded time and memory (a pose
// at X = 1e16 once looped for ever, one 1e300 m aside filled memory; issue 27), and throws
// nothing but groundcal::Error.
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "fuzz_common.h"
#include "groundcal/result.h"
#include "groundcal/views.h"

namespace {

using namespace groundcal;

// Frames of a result drawn at most: the time per input stays that of a few pictures.
constexpr std::size_t kMaxDrawn = 3;

struct Scene {
  Dataset dataset;
  cv::Mat photo;
  ViewOptions options;
};

const Scene& TheScene() {
  static const Scene scene = [] {
    Scene s;
    CameraIntrinsics& c = s.dataset.camera;
    c.width = 160;
    c.height = 120;
    c.fx = c.fy = 120.0;
    c.cx = 80.0;
    c.cy = 60.0;
    c.distortion = {-0.2, 0.05, 0.001, -0.001};
    s.dataset.camera_x = 1.8;
    LineSet lanes;
    lanes.name = "lanes";
    lanes.offsets = {-1.75, 1.75, 5.25};
    LineSet stops;
    stops.name = "stops";
    stops.direction_deg = 90.0;
    stops.offsets = {6.0, 12.0};
    s.dataset.line_sets = {lanes, stops};
    Frame frame;
    frame.id = "f";
    for (int k = 0; k < 2; ++k) {
      LineObservation line;
      line.set = "lanes";
      line.index = k;
      line.points = {{40.0 + 60 * k, 110.0}, {70.0 + 10 * k, 70.0}, {76.0 + 3 * k, 62.0}};
      frame.lines.push_back(line);
    }
    s.dataset.frames = {frame};
    s.photo = cv::Mat(c.height, c.width, CV_8UC1, cv::Scalar(90));
    cv::line(s.photo, {40, 119}, {78, 60}, cv::Scalar(230), 2);
    // The default range at a coarser resolution: 95 x 40 pixels.
    s.options.metres_per_pixel = 0.4;
    return s;
  }();
  return scene;
}

void Draw(const FrameResult& frame) {
  const Scene& s = TheScene();
  const cv::Mat overlay = DrawOverlay(s.photo, s.dataset, s.dataset.frames[0], &frame, s.options);
  if (overlay.rows != s.photo.rows || overlay.cols != s.photo.cols)
    fuzz::Fail("DrawOverlay: a picture not of the photo's size");
  if (!frame.ok) return;
  const cv::Mat view = BirdsEyeView(s.photo, s.dataset.camera, frame.pose, s.dataset.camera_x,
                                    s.dataset.line_sets, s.options);
  if (view.rows != 95 || view.cols != 40) fuzz::Fail("BirdsEyeView: not the view's size");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::ExpectOnlyGroundcalErrors("ReadResult", [&] {
    std::istringstream in(fuzz::AsText(data, size));
    const Result result = ReadResult(in, "input");
    fuzz::CheckResultNumbers(result, "ReadResult");
    fuzz::CheckResultRoundTrip(result, "result");
    fuzz::ExpectOnlyGroundcalErrors("the views", [&] {
      for (std::size_t k = 0; k < result.frames.size() && k < kMaxDrawn; ++k)
        Draw(result.frames[k]);
    });
  });
  return 0;
}
