// What the online calibrator (online.h) says of each frame, and its JSON Lines form, one object
// per line (dataset-format.md, "Track output"; groundcal track writes it). Here, apart from the
// calibrator, so that the formats layer writes it without the Ceres side.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"

namespace groundcal {

enum class TrackState { kCalibrating, kValid, kRecalibrating, kInvalid };
const char* TrackStateName(TrackState state);  // "calibrating", "valid", "recalibrating", "invalid"

// What Update returns for one frame.
struct OnlineEstimate {
  std::string id;
  std::optional<double> time;
  bool used = false;                  // the frame is in the smoother
  std::string reason;                 // why not, when not used (the batch's reasons)
  std::vector<std::string> warnings;  // line sets of a used frame left out, and why
  // This frame's compensated pose (the mount and its body motion) and its sigma; none when the
  // frame is not used.
  std::optional<GroundPose> pose;
  std::optional<GroundPose> sigma;
  // The mount so far and its sigma (none before the first used frame; a component in
  // `unobservable` is not observed: its sigma in mount_sigma is NaN).
  std::optional<GroundPose> mount;
  std::optional<GroundPose> mount_sigma;
  std::vector<PoseParameter> unobservable;
  TrackState state = TrackState::kCalibrating;
  double progress = 0.0;     // 0-100: how far calibrating (or recalibrating) is; 100 when valid
  std::string state_reason;  // in words: what is missing, what changed, which limit is broken
  int frames_used = 0;       // used frames since the start or the last reset
  double change_chi2 = 0.0;  // the change test's chi2 per component (0 before it runs)
  double latency_ms = 0.0;   // Update's own time
};

// One line of groundcal track's output, without its newline: every key of OnlineEstimate, with
// `pose`, `sigma`, `mount`, `mount_sigma` null when absent (a component in `unobservable` null in
// `mount_sigma`), `reason` only for a frame not used; numbers in full precision.
std::string TrackEstimateJson(const OnlineEstimate& estimate);

}  // namespace groundcal
