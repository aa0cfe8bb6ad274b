// The maths of `groundcal export`: a camera's pose in the frames and rotation conventions of
// robotics software (the formats themselves are written by export_file.h).
//
// No change of axes is needed. groundcal's ground frame G is REP 103's base_link (x forward,
// y left, z up) and its camera frame C is REP 103's optical frame (z forward, x right, y down),
// so that base_link -> camera optical frame is R_gc with the camera's centre less base_link's
// origin: p_base_link = R_gc p_c + (t - base_link), base_link's axes being G's.
//
// What differs between the formats is how they write the rotation:
//   - a 4x4 matrix [R t; 0 0 0 1] (OpenCV, JSON), or its inverse camera_from_ground;
//   - a unit quaternion (ROS's geometry_msgs/Transform), here with w >= 0;
//   - OpenCV's Rodrigues vector of camera_from_ground (pose.h, ToOpenCv);
//   - URDF's rpy: fixed axes, roll about X, then pitch about Y, then yaw about Z:
//       R = Rz(yaw) Ry(pitch) Rx(roll)                  (urdfdom's Rotation::setFromRPY)
//     which is groundcal's VehicleRotation with the pitch's sign turned: groundcal's pitch is
//     "optical axis up is positive", a rotation by -pitch about Y. And the URDF angles are those
//     of R_gc itself, N included (a level, forward camera is rpy = (-90, 0, -90) deg), where
//     groundcal's yaw, pitch, roll are those of R_gc N^T.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/pose.h"
#include "groundcal/result.h"

namespace groundcal {

// [R t; 0 0 0 1]: p_g = R p_c + t in homogeneous coordinates.
Eigen::Matrix4d GroundFromCameraMatrix(const GroundFromCamera& ground_from_camera);
// Its inverse [R^T  -R^T t; 0 0 0 1] (exact: no general inversion), p_c from p_g: OpenCV's
// extrinsics as a matrix.
Eigen::Matrix4d CameraFromGroundMatrix(const GroundFromCamera& ground_from_camera);

// The unit quaternion of a rotation matrix, with w >= 0 (q and -q are the same rotation).
Eigen::Quaterniond RotationQuaternion(const Eigen::Matrix3d& rotation);

// URDF's fixed-axis roll, pitch, yaw (radians) to a rotation: Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d UrdfRotation(const Eigen::Vector3d& roll_pitch_yaw);
// The inverse: roll, pitch, yaw (radians) with UrdfRotation(rpy) = rotation; pitch in
// [-pi/2, pi/2], roll and yaw in [-pi, pi]. At pitch = +-90 deg (gimbal lock: only yaw - roll or
// yaw + roll is defined) roll is 0 and yaw takes the whole rotation about Z.
Eigen::Vector3d UrdfRpy(const Eigen::Matrix3d& rotation);

// Throws InputError "WHAT \"NAME\": ..." unless `name` is 1 to 256 letters, digits and _ / . -,
// not starting with - or /: a name that a shell, XML and YAML take as it is, and tf2 accepts.
void CheckFrameName(const std::string& name, const std::string& what);

// The frames of the robot that the camera's pose is exported into.
struct RobotFrames {
  // The parent frame: REP 103's base_link, whose axes are G's.
  std::string parent = "base_link";
  // The camera's optical frame (REP 103: z forward, x right, y down), groundcal's camera frame.
  std::string camera = "camera_optical_frame";
  // base_link's origin in G, metres (its axes are G's): where on the vehicle base_link is,
  // relative to the ground point that G's origin is.
  Eigen::Vector3d base_link_in_ground = Eigen::Vector3d::Zero();

  // The camera's pose in the parent frame: rotation R_gc, translation t - base_link_in_ground.
  GroundFromCamera ParentFromCamera(const GroundFromCamera& ground_from_camera) const;
  // Frame names as CheckFrameName, different; base_link_in_ground finite, within
  // kMaxGroundDistance. Throws InputError naming the field.
  void Check() const;
};

// One pose of a result, to export.
struct ExportedPose {
  std::string of;  // "mount" or "frame ID"
  GroundPose pose;
  // 1 sigma of each number (deg, m), where the result has it; the numbers of `unobservable`
  // (held at their seed) have none.
  std::optional<GroundPose> sigma;
  std::vector<std::string> unobservable;
  // The transform: X of the centre the pose's x, or `camera_x` where it has none.
  GroundFromCamera ground_from_camera;
  std::string result;  // the result file it is from, for the files' comments
};

// The mount of `result` (empty `frame_id`) or the pose of its frame `frame_id`, with their
// sigma. `camera_x` is the X of the optical centre where the pose has none (the dataset's
// camera_position.x). Throws InputError "<source>: ..." when the result has no mount (naming
// --frame and a few of its frame ids), when no frame has the id, or when that frame was not
// solved (with its reason).
ExportedPose SelectPose(const Result& result, const std::string& frame_id, double camera_x,
                        const std::string& source);

// "yaw", "yaw and lateral", "yaw, pitch and lateral".
std::string NamesInWords(const std::vector<std::string>& names);
// How to have the mount numbers of `unobservable` (held at their seed) estimated, as the end of
// a sentence: "refine or calibrate again with --heading-sigma S (...) and ..., or with --model
// per_frame (...)"; "" when none is named.
std::string HowToObserve(const std::vector<std::string>& unobservable);
// Throws InputError "<result>: the mount's yaw and lateral are not observed (...): to observe
// them, <HowToObserve>; to export the seed anyway, give ALLOW (...)" when the pose has a number
// held at its seed (`unobservable`): a robot must not load a seed as a measurement. `allow` names
// the override (--allow-unobserved, or Python's allow_unobserved=True).
void CheckObservedForExport(const ExportedPose& pose, const std::string& allow);

}  // namespace groundcal
