// Fuzz harness: the target reader (ReadTarget, dataset-format.md "Target"). A target it accepts
// must pass Target::Check, hold finite numbers only, give line sets that LineSet::Check accepts
// (the chessboard's rows and columns too), and read back from what WriteTarget writes to the
// same target (every value, bit for bit) and the same text. Then what it accepts configures the
// detector: a Detector of a small camera (64 x 48) with the target searches a plain image and a
// striped one, throwing nothing but groundcal::Error (every field reaches the search: the line
// sets' markings and widths, the chessboard's pattern, the mount guess, the roi).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "fuzz_common.h"
#include "groundcal/detect.h"
#include "groundcal/error.h"
#include "groundcal/target.h"

namespace {

using namespace groundcal;

void CheckFinite(double value, const char* what) {
  if (!std::isfinite(value)) fuzz::Fail(std::string("ReadTarget accepted a non-finite ") + what);
}

void CheckTarget(const Target& target) {
  for (const TargetLineSet& set : target.line_sets) {
    CheckFinite(set.set.direction_deg, "direction_deg");
    for (const double offset : set.set.offsets) CheckFinite(offset, "offset");
    CheckFinite(set.set.offset_sigma, "offset_sigma");
    CheckFinite(set.marking_width, "marking_width");
    for (std::size_t k = 0; k < set.set.offsets.size(); ++k) {
      const ResolvedLine line = set.Line(k);
      CheckFinite(line.marking_width, "line's marking_width");
      if (line.marking_width < 0.0) fuzz::Fail("ReadTarget accepted a negative marking_width");
    }
  }
  CheckFinite(target.camera_x, "camera_position.x");
  if (target.mount_guess) {
    CheckFinite(target.mount_guess->yaw, "mount_guess.yaw");
    CheckFinite(target.mount_guess->pitch, "mount_guess.pitch");
    CheckFinite(target.mount_guess->roll, "mount_guess.roll");
    CheckFinite(target.mount_guess->height, "mount_guess.height");
    CheckFinite(target.mount_guess->lateral, "mount_guess.lateral");
  }
  if (target.roi) {
    CheckFinite(target.roi->near, "roi.near");
    CheckFinite(target.roi->far, "roi.far");
  }
  try {
    target.Check("input");
    for (const LineSet& set : target.DatasetLineSets()) set.Check("input");
  } catch (const Error& e) {
    fuzz::Fail(std::string("ReadTarget accepted a target that the checks refuse: ") + e.what());
  }
}

// Whether two targets hold the same values (numbers bit for bit: -0.0 is not 0.0), so that a
// writer that drops a key is caught (its text would read back and write the same).
bool Same(double a, double b) { return a == b && std::signbit(a) == std::signbit(b); }
bool Same(const std::optional<double>& a, const std::optional<double>& b) {
  return a.has_value() == b.has_value() && (!a || Same(*a, *b));
}

bool SameTarget(const Target& a, const Target& b) {
  if (a.line_sets.size() != b.line_sets.size()) return false;
  for (std::size_t k = 0; k < a.line_sets.size(); ++k) {
    const TargetLineSet& x = a.line_sets[k];
    const TargetLineSet& y = b.line_sets[k];
    if (x.set.name != y.set.name || !Same(x.set.direction_deg, y.set.direction_deg) ||
        x.set.offsets.size() != y.set.offsets.size() ||
        !Same(x.set.offset_sigma, y.set.offset_sigma) || !Same(x.marking_width, y.marking_width) ||
        x.marking != y.marking || x.dashed != y.dashed || x.lines.size() != y.lines.size()) {
      return false;
    }
    for (std::size_t j = 0; j < x.set.offsets.size(); ++j) {
      if (!Same(x.set.offsets[j], y.set.offsets[j])) return false;
    }
    for (std::size_t j = 0; j < x.lines.size(); ++j) {
      if (x.lines[j].marking != y.lines[j].marking || x.lines[j].dashed != y.lines[j].dashed ||
          !Same(x.lines[j].marking_width, y.lines[j].marking_width)) {
        return false;
      }
    }
  }
  if (!Same(a.camera_x, b.camera_x) || a.mount_guess.has_value() != b.mount_guess.has_value() ||
      a.roi.has_value() != b.roi.has_value() ||
      a.chessboard.has_value() != b.chessboard.has_value()) {
    return false;
  }
  if (a.mount_guess) {
    const GroundPose& p = *a.mount_guess;
    const GroundPose& q = *b.mount_guess;
    if (!Same(p.yaw, q.yaw) || !Same(p.pitch, q.pitch) || !Same(p.roll, q.roll) ||
        !Same(p.height, q.height) || !Same(p.lateral, q.lateral) || !Same(p.x, q.x)) {
      return false;
    }
  }
  if (a.roi && (!Same(a.roi->near, b.roi->near) || !Same(a.roi->far, b.roi->far))) return false;
  return !a.chessboard || (a.chessboard->columns == b.chessboard->columns &&
                           a.chessboard->rows == b.chessboard->rows &&
                           Same(a.chessboard->square, b.chessboard->square));
}

std::string Written(const Target& target) {
  std::ostringstream out;
  try {
    WriteTarget(target, out);
  } catch (const Error& e) {
    fuzz::Fail(std::string("WriteTarget refused a target ReadTarget accepted: ") + e.what());
  }
  return out.str();
}

void Detect(const Target& target) {
  static const CameraIntrinsics camera = [] {
    CameraIntrinsics c;
    c.width = 64;
    c.height = 48;
    c.fx = c.fy = 50.0;
    c.cx = 32.0;
    c.cy = 24.0;
    return c;
  }();
  static const cv::Mat plain(48, 64, CV_8UC1, cv::Scalar(100));
  static const cv::Mat striped = [] {
    cv::Mat image(48, 64, CV_8UC1, cv::Scalar(60));
    for (int c = 8; c < 64; c += 16) cv::line(image, {c, 47}, {31, 20}, cv::Scalar(220), 2);
    for (int r = 0; r < 48; r += 12) image.rowRange(r, r + 6).colRange(0, 32) += 100;
    return image;
  }();
  const Detector detector(camera, target);
  for (const cv::Mat* image : {&plain, &striped}) {
    const FrameDetection d = detector.Detect(*image, "f");
    if (d.frame.rejected && d.frame.rejected->empty())
      fuzz::Fail("Detector: a frame refused without a reason");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::QuietLogging(), true);
  (void)quiet;
  Target target;
  bool read = false;
  fuzz::ExpectOnlyGroundcalErrors("ReadTarget", [&] {
    std::istringstream in(fuzz::AsText(data, size));
    target = ReadTarget(in, "input");
    read = true;
  });
  if (!read) return 0;
  CheckTarget(target);
  const std::string text = Written(target);
  std::istringstream in(text);
  Target again;
  try {
    again = ReadTarget(in, "written");
  } catch (const Error& e) {
    fuzz::Fail(std::string("ReadTarget refused what WriteTarget wrote: ") + e.what() + "\n" + text);
  }
  if (!SameTarget(again, target))
    fuzz::Fail("a target read back differs from the one written:\n" + text);
  if (Written(again) != text) fuzz::Fail("a target read back writes differently:\n" + text);
  fuzz::ExpectOnlyGroundcalErrors("Detector", [&] { Detect(target); });
  return 0;
}
