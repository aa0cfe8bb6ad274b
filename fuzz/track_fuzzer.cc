// Fuzz harness: the online calibrator (groundcal track). Two readings of each input:
//  - a dataset: the reader's header and frames;
//  - track --stdin's lines: the first line a dataset header (ReadDatasetHeaderFile, from a file
//    of this process), every later line a frame (ReadFrameJson), a line it refuses skipped as
//    track --stdin skips it, blank lines ignored.
// Either way the frames go through an OnlineCalibrator one by one (a short window, so that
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
#include "groundcal/error.h"
#include "groundcal/online.h"
#include "groundcal/track_estimate.h"

namespace {

using namespace groundcal;

// Frames at most, so that one input stays well under a second.
constexpr std::size_t kMaxFrames = 40;

void CheckPose(const std::optional<GroundPose>& pose, const char* what) {
  if (pose && !IsFinite(*pose)) fuzz::Fail(std::string("track: ") + what + " not finite");
}

OnlineOptions Options() {
  OnlineOptions options;
  options.window = 6;
  options.change_frames = 3;
  options.min_frames = 2;
  options.confirm_frames = 1;
  options.change_confirm = 1;
  options.refine.loss = LossType::kHuber;
  return options;
}

void Check(const OnlineEstimate& e) {
  CheckPose(e.pose, "pose");
  CheckPose(e.sigma, "sigma");
  CheckPose(e.mount, "mount");
  if (e.used == !e.reason.empty()) fuzz::Fail("track: reason set for a used frame, or missing");
  if (!(e.progress >= 0.0 && e.progress <= 100.0)) fuzz::Fail("track: progress out of range");
  if (TrackEstimateJson(e).find('\n') != std::string::npos) fuzz::Fail("track: line break");
}

// The input as track --stdin reads it: a header line, then a frame per line.
void AsLines(const std::string& text) {
  const std::size_t end = text.find('\n');
  if (end == std::string::npos) return;
  const std::string header_line = text.substr(0, end);
  Dataset header;
  try {
    header = ReadDatasetHeaderFile(fuzz::WriteScratchFile(
        "header.json", reinterpret_cast<const std::uint8_t*>(header_line.data()),
        header_line.size()));
  } catch (const Error&) {
    return;
  }
  OnlineCalibrator calibrator(header, Options());
  std::size_t frames = 0;
  for (std::size_t begin = end + 1; begin < text.size() && frames < kMaxFrames;) {
    std::size_t stop = text.find('\n', begin);
    if (stop == std::string::npos) stop = text.size();
    const std::string line = text.substr(begin, stop - begin);
    begin = stop + 1;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    Frame frame;
    try {
      frame = ReadFrameJson(line, "<stdin>");
    } catch (const InputError&) {
      continue;  // track --stdin: "line skipped"
    }
    ++frames;
    Check(calibrator.Update(frame));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::QuietLogging(), true);
  (void)quiet;
  const std::string text = fuzz::AsText(data, size);
  fuzz::ExpectOnlyGroundcalErrors("track", [&] {
    std::istringstream in(text);
    const Dataset dataset = ReadDataset(in, "input");
    OnlineCalibrator calibrator(dataset, Options());
    for (std::size_t i = 0; i < dataset.frames.size() && i < kMaxFrames; ++i)
      Check(calibrator.Update(dataset.frames[i]));
  });
  fuzz::ExpectOnlyGroundcalErrors("track --stdin", [&] { AsLines(text); });
  return 0;
}
