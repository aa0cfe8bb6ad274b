// Detector: the checks, the dataset header and the choice between the chessboard and the
// markings detector.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <string>

#include "detect_internal.h"
#include "groundcal/closed_form.h"
#include "groundcal/detect.h"
#include "groundcal/error.h"

namespace groundcal {

Detector::Detector(const CameraIntrinsics& camera, const Target& target, DetectOptions options)
    : camera_(camera), target_(target), options_(options) {
  camera_.Check();
  target_.Check();
  line_sets_ = DetectionLineSets(target_);
}

Dataset Detector::DatasetHeader() const {
  Dataset dataset;
  dataset.camera = camera_;
  dataset.camera_x = target_.camera_x;
  for (const DetectionLineSet& set : line_sets_) dataset.line_sets.push_back(set.set);
  return dataset;
}

FrameDetection Detector::Detect(const cv::Mat& image, const std::string& id,
                                const std::optional<GroundPose>& prior) const {
  const std::string what = "frame " + id;
  if (image.cols != camera_.width || image.rows != camera_.height) {
    throw InputError(what + ": the image is " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + ", the camera's " +
                     std::to_string(camera_.width) + "x" + std::to_string(camera_.height));
  }
  const cv::Mat grey = ToGrey8(image, what);
  FrameDetection detection =
      target_.chessboard ? internal::DetectChessboard(grey, *target_.chessboard, id)
                         : internal::DetectMarkings(grey, camera_, target_, line_sets_, options_,
                                                    prior ? prior : target_.mount_guess, id);
  detection.frame.id = id;
  detection.vanishing_rays.resize(line_sets_.size());
  if (detection.frame.rejected) return detection;
  // The lines must agree on one pose: a line associated with the wrong offset (or no marking
  // at all) shows as a closed form that does not fit them.
  const Dataset header = DatasetHeader();
  try {
    const ClosedFormSolution solution = SolveFrame(header, detection.frame);
    if (solution.rms_px > options_.max_frame_rms_px) {
      char text[160];
      std::snprintf(text, sizeof text,
                    "the lines do not agree on one pose (closed form RMS %.2f px, more than "
                    "%.2f): a line is associated with the wrong offset",
                    solution.rms_px, options_.max_frame_rms_px);
      detection.frame.rejected = text;
      return detection;
    }
    const GroundPose pose = solution.pose.ToPose(solution.x_observed);
    if (target_.mount_guess) {
      const GroundPose& guess = *target_.mount_guess;
      const auto turn = [](double a, double b) { return std::abs(std::remainder(a - b, 360.0)); };
      const double worst = std::max(
          {turn(pose.yaw, guess.yaw), turn(pose.pitch, guess.pitch), turn(pose.roll, guess.roll)});
      const double ratio = pose.height / guess.height;
      if (worst > options_.max_guess_angle_deg ||
          !(ratio <= options_.max_guess_height_ratio &&
            ratio >= 1.0 / options_.max_guess_height_ratio)) {
        char text[240];
        std::snprintf(text, sizeof text,
                      "the lines put the camera far from the mount guess (yaw %.1f, pitch %.1f, "
                      "roll %.1f deg, height %.2f m against %.1f, %.1f, %.1f, %.2f): lines that "
                      "are no markings were taken for the target's",
                      pose.yaw, pose.pitch, pose.roll, pose.height, guess.yaw, guess.pitch,
                      guess.roll, guess.height);
        detection.frame.rejected = text;
        return detection;
      }
    }
    detection.closed_form = pose;
    detection.closed_form_rms_px = solution.rms_px;
  } catch (const Error& e) {
    detection.frame.rejected = std::string("the closed form cannot solve the lines: ") + e.what();
  }
  return detection;
}

}  // namespace groundcal
