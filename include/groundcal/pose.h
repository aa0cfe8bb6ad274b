// The camera's pose on the ground: yaw, pitch, roll, height, lateral (geometry.md, "Pose").
//
// Ground frame G: X forward, Y left, Z up, ground plane Z = 0. Camera frame C: OpenCV's
// (x right, y down, z along the optical axis).
//
//   R_gc = Rz(yaw) * Ry(-pitch) * Rx(roll) * N,   N = [[0,0,1],[-1,0,0],[0,-1,0]]
//   p_g  = R_gc * p_c + t,                         t = (x, lateral, height)
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <optional>

namespace groundcal {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;

// The five numbers of the paper (psi, theta, phi, h, b). Angles are in DEGREES, as in every file
// and report, so that files round-trip bit for bit; the geometry converts where it needs to.
struct GroundPose {
  double yaw = 0.0;      // deg, rotation about Z; optical axis turned left is positive
  double pitch = 0.0;    // deg, optical axis up is positive
  double roll = 0.0;     // deg, clockwise seen from behind along the direction of travel
  double height = 0.0;   // m, Z of the optical centre (> 0)
  double lateral = 0.0;  // m, Y of the optical centre, left positive
  // m, X of the optical centre, only where it is observable (line sets in two directions);
  // otherwise the dataset's camera_position.x applies.
  std::optional<double> x;
};

// The fixed axis swap N from a level, forward-looking camera to G (columns: camera x, y, z in G).
Eigen::Matrix3d CameraAxesInGround();

// Camera-to-ground transform p_g = rotation * p_c + translation.
struct GroundFromCamera {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // R_gc
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   // optical centre in G

  // `default_x` is used when the pose carries no x.
  static GroundFromCamera FromPose(const GroundPose& pose, double default_x = 0.0);
  // The pose of this transform; the X of the centre goes to `x` only when `with_x` is set.
  GroundPose ToPose(bool with_x = false) const;
};

// Rz(yaw) * Ry(-pitch) * Rx(roll): the rotation of a vehicle (or of anything whose forward axis
// is X) with these angles, radians. Templated so that the Ceres residuals use the same code.
template <typename T>
Eigen::Matrix<T, 3, 3> VehicleRotation(const T& yaw, const T& pitch, const T& roll) {
  using std::cos;
  using std::sin;
  const T cy = cos(yaw), sy = sin(yaw);
  const T cp = cos(pitch), sp = sin(pitch);
  const T cr = cos(roll), sr = sin(roll);
  Eigen::Matrix<T, 3, 3> rz, ry, rx;
  rz << cy, -sy, T(0), sy, cy, T(0), T(0), T(0), T(1);
  // Ry(-pitch): an upward (positive) pitch lifts the forward axis towards +Z.
  ry << cp, T(0), -sp, T(0), T(1), T(0), sp, T(0), cp;
  rx << T(1), T(0), T(0), T(0), cr, -sr, T(0), sr, cr;
  return rz * ry * rx;
}

// R_gc = VehicleRotation(yaw, pitch, roll) * N from yaw, pitch, roll in radians.
template <typename T>
Eigen::Matrix<T, 3, 3> GroundFromCameraRotation(const T& yaw, const T& pitch, const T& roll) {
  Eigen::Matrix<T, 3, 3> n;
  n << T(0), T(0), T(1), T(-1), T(0), T(0), T(0), T(-1), T(0);
  return VehicleRotation(yaw, pitch, roll) * n;
}
// Yaw, pitch, roll (radians) of a rotation R_gc, read from M = R_gc * N^T (geometry.md);
// templated for the Ceres residuals.
template <typename T>
Eigen::Matrix<T, 3, 1> YawPitchRoll(const Eigen::Matrix<T, 3, 3>& ground_from_camera) {
  using std::asin;
  using std::atan2;
  // M = R N^T; N^T has rows (0, -1, 0), (0, 0, -1), (1, 0, 0) as columns: M(:, 0) = R(:, 2),
  // M(:, 1) = -R(:, 0), M(:, 2) = -R(:, 1).
  const T m00 = ground_from_camera(0, 2), m10 = ground_from_camera(1, 2);
  T m20 = ground_from_camera(2, 2);
  const T m21 = -ground_from_camera(2, 0), m22 = -ground_from_camera(2, 1);
  if (m20 > T(1)) m20 = T(1);
  if (m20 < T(-1)) m20 = T(-1);
  return Eigen::Matrix<T, 3, 1>(atan2(m10, m00), asin(m20), atan2(m21, m22));
}
Eigen::Vector3d YawPitchRollFromRotation(const Eigen::Matrix3d& ground_from_camera);

// OpenCV's camera-from-ground transform: what cv::solvePnP returns for points given in G.
struct OpenCvExtrinsics {
  Eigen::Vector3d rvec = Eigen::Vector3d::Zero();  // Rodrigues vector of R_cg
  Eigen::Vector3d tvec = Eigen::Vector3d::Zero();  // t_cg
};

OpenCvExtrinsics ToOpenCv(const GroundFromCamera& ground_from_camera);
GroundFromCamera FromOpenCv(const OpenCvExtrinsics& camera_from_ground);

// The board-on-the-ground helper (geometry.md): for a board lying on the ground with its x
// axis along X and its y axis along -Y, with its origin at `board_origin_on_ground` = (X, Y),
// board coordinates are p_b = F (p_g - origin) with F = diag(1, -1, -1). `camera_from_board` is
// what cv::solvePnP / cv::calibrateCamera return for the board's corners.
GroundFromCamera FromBoardOnGround(const OpenCvExtrinsics& camera_from_board,
                                   const Eigen::Vector2d& board_origin_on_ground);
// The inverse: the camera-from-board extrinsics of a board lying at `board_origin_on_ground`.
OpenCvExtrinsics ToBoardOnGround(const GroundFromCamera& ground_from_camera,
                                 const Eigen::Vector2d& board_origin_on_ground);

// Angle of the rotation between two rotation matrices, in degrees.
double RotationDifferenceDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace groundcal
