// Fuzz harness: the online calibrator (groundcal track). A dataset the reader accepts gives the
// header and the frames; they go through an OnlineCalibrator one by one (a short window, so that
// frames are marginalised and the change test runs within a few frames; one solver iteration).
// Every estimate must be writable as a track line, its numbers finite where present, its progress
// within [0, 100], and `reason` set exactly when the frame is not used.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "fuzz_common.h"
#include "groundcal/dataset.h"
#include "groundcal/online.h"
#include "groundcal/track_estimate.h"

namespace {

using namespace groundcal;

// Frames at most, so that one input stays well under a second.
constexpr std::size_t kMaxFrames = 40;

void CheckPose(const std::optional<GroundPose>& pose, const char* what) {
  if (pose && !IsFinite(*pose)) fuzz::Fail(std::string("track: ") + what + " not finite");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::QuietLogging(), true);
  (void)quiet;
  fuzz::ExpectOnlyGroundcalErrors("track", [&] {
    std::istringstream in(fuzz::AsText(data, size));
    const Dataset dataset = ReadDataset(in, "input");
    OnlineOptions options;
    options.window = 6;
    options.change_frames = 3;
    options.min_frames = 2;
    options.confirm_frames = 1;
    options.change_confirm = 1;
    options.refine.loss = LossType::kHuber;
    OnlineCalibrator calibrator(dataset, options);
    for (std::size_t i = 0; i < dataset.frames.size() && i < kMaxFrames; ++i) {
      const OnlineEstimate e = calibrator.Update(dataset.frames[i]);
      CheckPose(e.pose, "pose");
      CheckPose(e.sigma, "sigma");
      CheckPose(e.mount, "mount");
      if (e.used == !e.reason.empty()) fuzz::Fail("track: reason set for a used frame, or missing");
      if (!(e.progress >= 0.0 && e.progress <= 100.0)) fuzz::Fail("track: progress out of range");
      if (TrackEstimateJson(e).find('\n') != std::string::npos) fuzz::Fail("track: line break");
    }
  });
  return 0;
}
