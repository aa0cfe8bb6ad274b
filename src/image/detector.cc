// Detector: the checks, the dataset header and the choice between the chessboard and the
// markings detector.
#include <opencv2/core.hpp>
#include <string>

#include "detect_internal.h"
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
  return detection;
}

}  // namespace groundcal
