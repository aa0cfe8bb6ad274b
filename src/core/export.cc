#include "groundcal/export.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "check_util.h"
#include "groundcal/error.h"

namespace groundcal {

Eigen::Matrix4d GroundFromCameraMatrix(const GroundFromCamera& g) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = g.rotation;
  m.topRightCorner<3, 1>() = g.translation;
  return m;
}

Eigen::Matrix4d CameraFromGroundMatrix(const GroundFromCamera& g) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = g.rotation.transpose();
  m.topRightCorner<3, 1>() = -(g.rotation.transpose() * g.translation);
  return m;
}

Eigen::Quaterniond RotationQuaternion(const Eigen::Matrix3d& rotation) {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

// URDF's Rz(yaw) Ry(pitch) Rx(roll) is VehicleRotation(yaw, -pitch, roll): VehicleRotation turns
// by -pitch about Y (pose.h). The one copy of the elementary rotations.
Eigen::Matrix3d UrdfRotation(const Eigen::Vector3d& rpy) {
  return VehicleRotation(rpy[2], -rpy[1], rpy[0]);
}

Eigen::Vector3d UrdfRpy(const Eigen::Matrix3d& r) {
  // cos(pitch) = |(r00, r10)|. Below this the yaw and roll that atan2 reads off rounding noise
  // do not give the rotation back: the gimbal lock.
  constexpr double kLockedCosine = 1e-12;
  if (std::hypot(r(0, 0), r(1, 0)) < kLockedCosine) {
    // Rz(yaw) Ry(+-90 deg) has r01 = -sin(yaw), r11 = cos(yaw), r20 = -+1.
    const double pitch = r(2, 0) < 0.0 ? kPi / 2.0 : -kPi / 2.0;
    return Eigen::Vector3d(0.0, pitch, std::atan2(-r(0, 1), r(1, 1)));
  }
  // groundcal's YawPitchRoll reads yaw, pitch, roll of M = R_gc N^T = VehicleRotation(...);
  // given R N it reads them of R itself, with the pitch's sign turned.
  const Eigen::Vector3d ypr = YawPitchRollFromRotation(r * CameraAxesInGround());
  return Eigen::Vector3d(ypr[2], -ypr[1], ypr[0]);
}

GroundFromCamera RobotFrames::ParentFromCamera(const GroundFromCamera& g) const {
  GroundFromCamera parent_from_camera = g;
  parent_from_camera.translation = g.translation - base_link_in_ground;
  return parent_from_camera;
}

void CheckFrameName(const std::string& name, const std::string& what) {
  constexpr std::size_t kMaxName = 256;
  const auto allowed = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '/' || c == '.' || c == '-';
  };
  if (name.empty() || name.size() > kMaxName || name[0] == '-' || name[0] == '/' ||
      !std::all_of(name.begin(), name.end(), allowed)) {
    throw InputError(what + " " + internal::Quoted(name) +
                     ": a name is 1 to 256 letters, digits and _ / . - (not starting with - or /)");
  }
}

void RobotFrames::Check() const {
  CheckFrameName(parent, "parent frame");
  CheckFrameName(camera, "camera frame");
  if (parent == camera) {
    throw InputError("camera frame " + internal::Quoted(camera) + ": the same as the parent frame");
  }
  static const char* const kAxes[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    internal::CheckGroundDistance("base_link_in_ground", kAxes[k], base_link_in_ground[k]);
  }
}

namespace {

// "000000, 000001, 000002, ... (50 frames)": a few ids of the result, for a message.
std::string SomeFrameIds(const Result& result, bool solved_only) {
  constexpr std::size_t kShown = 5;
  std::string text;
  std::size_t listed = 0, candidates = 0;
  for (const FrameResult& f : result.frames) {
    if (solved_only && !f.ok) continue;
    ++candidates;
    if (listed < kShown) {
      text += (listed ? ", " : "") + internal::Quoted(f.id);
      ++listed;
    }
  }
  if (candidates > listed) text += ", ... (" + std::to_string(candidates) + " frames)";
  return text;
}

}  // namespace

ExportedPose SelectPose(const Result& result, const std::string& frame_id, double camera_x,
                        const std::string& source) {
  ExportedPose e;
  e.result = source;
  if (frame_id.empty()) {
    if (!result.mount) {
      const std::string solved = SomeFrameIds(result, /*solved_only=*/true);
      throw InputError(source + ": the result has no mount (method " +
                       internal::Quoted(result.method) +
                       "): give --frame ID to export one frame's pose" +
                       (solved.empty() ? std::string(" (no frame of it was solved)")
                                       : " (solved frames: " + solved + ")"));
    }
    e.of = "mount";
    e.pose = *result.mount;
    e.sigma = result.mount_sigma;
    e.unobservable = result.mount_unobservable;
  } else {
    const auto frame = std::find_if(result.frames.begin(), result.frames.end(),
                                    [&](const FrameResult& f) { return f.id == frame_id; });
    if (frame == result.frames.end()) {
      throw InputError(source + ": no frame " + internal::Quoted(frame_id) +
                       " in the result (its frames: " + SomeFrameIds(result, false) + ")");
    }
    if (!frame->ok) {
      throw InputError(source + ": frame " + internal::Quoted(frame_id) +
                       " was not solved: " + frame->error);
    }
    e.of = "frame " + frame_id;
    e.pose = frame->pose;
    e.sigma = frame->sigma;
  }
  e.ground_from_camera = GroundFromCamera::FromPose(e.pose, camera_x);
  return e;
}

std::string NamesInWords(const std::vector<std::string>& names) {
  std::string text;
  for (std::size_t k = 0; k < names.size(); ++k) {
    text += (k == 0 ? "" : k + 1 == names.size() ? " and " : ", ") + names[k];
  }
  return text;
}

std::string HowToObserve(const std::vector<std::string>& unobservable) {
  // The body motion whose free split holds each mount number (refine.h), and its prior's flag.
  static const struct {
    const char* number;
    const char* flag;
  } kPriors[] = {{"yaw", "--heading-sigma S (a prior on the vehicle's heading wander, deg)"},
                 {"lateral", "--lateral-sigma S (a prior on its lateral wander in the lane, m)"},
                 {"pitch", "--body-pitch-sigma S (a prior on the body's pitch, deg)"},
                 {"roll", "--body-roll-sigma S (a prior on the body's roll, deg)"},
                 {"height", "--body-heave-sigma S (a prior on the body's heave, m)"}};
  std::vector<std::string> flags;
  for (const auto& prior : kPriors) {
    if (std::find(unobservable.begin(), unobservable.end(), prior.number) != unobservable.end()) {
      flags.push_back(prior.flag);
    }
  }
  if (flags.empty()) return "";
  return "refine or calibrate again with " + NamesInWords(flags) +
         ", or with --model per_frame (each frame's own pose, and their median)";
}

void CheckObservedForExport(const ExportedPose& e, const std::string& allow) {
  if (e.unobservable.empty()) return;
  const bool one = e.unobservable.size() == 1;
  throw InputError(e.result + ": the " + e.of + "'s " + NamesInWords(e.unobservable) +
                   (one ? " is" : " are") + " not observed (held at " +
                   (one ? "its seed" : "their seed") +
                   ", the frames' mean closed-form value, with no sigma), and a robot would load " +
                   (one ? "it" : "them") + " as measured: to observe " + (one ? "it" : "them") +
                   ", " + HowToObserve(e.unobservable) + "; to export the seed anyway, give " +
                   allow + " (the file then lists " + (one ? "it" : "them") + " as unobservable)");
}

}  // namespace groundcal
