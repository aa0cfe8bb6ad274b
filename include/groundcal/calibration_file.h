// calibration.yaml, the file `groundcal calibrate` writes for a robot's software to load: the
// camera-to-ground transform with its 1-sigma, as pose numbers, as a 4x4 matrix and as a
// quaternion and translation, the intrinsics used, the frames used and refused, and how it was
// made. OpenCV's YAML (cv::FileStorage reads it in one call); datasets/README.md, "Calibration".
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/result.h"

namespace groundcal {

struct Calibration {
  std::string model;  // the refinement's model: mount or per_frame
  // The camera-to-ground pose and its 1 sigma (deg, m). The mount model's static mount; the
  // per-frame model's median of the frames' poses (angles on the circle: MedianPose), with sigma
  // 1.4826 MAD / sqrt(frames), or the frames' median sigma / sqrt(frames) where that is larger
  // (few frames).
  GroundPose pose;
  std::optional<GroundPose> sigma;
  std::string pose_from;                  // "mount" or "median of N per-frame poses"
  std::vector<std::string> unobservable;  // pose numbers held at their seed, without a sigma
  double camera_x = 0.0;                  // X of the optical centre where the pose has none
  CameraIntrinsics camera;                // the intrinsics the poses are for
  std::optional<double> rms_px;           // residual RMS over the frames used
  int frames = 0;                         // in the recording
  std::vector<std::string> used;          // frame ids
  std::vector<std::pair<std::string, std::string>> refused;  // id, reason
  std::string version;                                       // groundcal's
  std::string command_line;
  // The self-check of the answer (model_check.h, CheckModel), where the caller made it: `checked`,
  // the per-frame model's residual RMS on the same frames (with the mount model), and, when the
  // model does not fit the frames, the sentence that says so (`problem`; empty when it fits):
  // then the pose is no answer. `model_choice`: why the model is the one used, where the caller
  // chose it (a chessboard: the per-frame model).
  bool checked = false;
  std::optional<double> per_frame_rms_px;
  std::string problem;
  std::string model_choice;
};

// The calibration of a refinement of `dataset` (groundcal calibrate, report; the Python module's
// calibrate): the mount and its sigma, or the per-frame model's median pose (MedianPose), with
// the sigma at least the frames' median sigma over sqrt(frames) (with few frames their spread
// says little; one frame: none); the frames used and refused (refused by the detector or
// unsolved, with the reason); `camera` with the intrinsics the refinement freed. `version` and
// `command_line` are the caller's to fill.
Calibration CalibrationFromResult(const Dataset& dataset, const Result& refined,
                                  const CameraIntrinsics& camera);

// The 1 sigma of one number of the pose; nullopt when there is none or the number is held
// (`unobservable`: its sigma in `sigma` is NaN).
std::optional<double> SigmaOf(const Calibration& calibration, PoseParameter parameter);
// One sentence for a person: what "held at its seed" means for the numbers of `unobservable`
// and how to have them estimated ("yaw and lateral are not observed: ..."); "" when there is
// none. calibrate's printout, calibration.yaml's comment and the report say it.
std::string HeldAtSeedSentence(const std::vector<std::string>& unobservable);
// Decimals to print a value and its sigma with: the sigma to two significant digits, at least
// `at_least`.
int DecimalsFor(std::optional<double> sigma, int at_least);

// The YAML text (cv::FileStorage's writer): format "groundcal-calibration", version 1.
std::string CalibrationYaml(const Calibration& calibration);

// The per-frame model's summary pose: each number's median over `poses`, and 1.4826 times its
// median absolute deviation over sqrt(poses) as its sigma. Angles (yaw, pitch, roll) are taken on
// the circle: unwrapped about their circular mean (CircularMeanDeg, circular.h) before the median
// and the deviations, the median wrapped back to [-180, 180]; rolls of 179 and -179 deg have the
// median 180 and a deviation of 1 deg, not 0 and 179. Throws InputError when `poses` is empty.
std::pair<GroundPose, GroundPose> MedianPose(const std::vector<GroundPose>& poses);

}  // namespace groundcal
