#include "groundcal/pose.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace groundcal {
namespace {

Eigen::Matrix3d Rodrigues(const Eigen::Vector3d& rvec) {
  const double angle = rvec.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rvec / angle).toRotationMatrix();
}

Eigen::Vector3d RodriguesVector(const Eigen::Matrix3d& rotation) {
  // OpenCV's convention (same as Eigen's angle-axis, angle in [0, pi]).
  cv::Matx33d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = rotation(i, j);
  }
  cv::Vec3d v;
  cv::Rodrigues(r, v);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

const Eigen::Matrix3d& BoardFlip() {
  static const Eigen::Matrix3d f = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return f;
}

}  // namespace

Eigen::Matrix3d CameraAxesInGround() {
  Eigen::Matrix3d n;
  n << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return n;
}

GroundFromCamera GroundFromCamera::FromPose(const GroundPose& pose, double default_x) {
  GroundFromCamera g;
  g.rotation =
      GroundFromCameraRotation(pose.yaw * kDegToRad, pose.pitch * kDegToRad, pose.roll * kDegToRad);
  g.translation = Eigen::Vector3d(pose.x.value_or(default_x), pose.lateral, pose.height);
  return g;
}

GroundPose GroundFromCamera::ToPose(bool with_x) const {
  const Eigen::Vector3d ypr = YawPitchRollFromRotation(rotation);
  GroundPose pose;
  pose.yaw = ypr[0] * kRadToDeg;
  pose.pitch = ypr[1] * kRadToDeg;
  pose.roll = ypr[2] * kRadToDeg;
  pose.lateral = translation.y();
  pose.height = translation.z();
  if (with_x) pose.x = translation.x();
  return pose;
}

Eigen::Vector3d YawPitchRollFromRotation(const Eigen::Matrix3d& ground_from_camera) {
  return YawPitchRoll<double>(ground_from_camera);
}

OpenCvExtrinsics ToOpenCv(const GroundFromCamera& ground_from_camera) {
  const Eigen::Matrix3d r_cg = ground_from_camera.rotation.transpose();
  OpenCvExtrinsics e;
  e.rvec = RodriguesVector(r_cg);
  e.tvec = -r_cg * ground_from_camera.translation;
  return e;
}

GroundFromCamera FromOpenCv(const OpenCvExtrinsics& camera_from_ground) {
  GroundFromCamera g;
  g.rotation = Rodrigues(camera_from_ground.rvec).transpose();
  g.translation = -g.rotation * camera_from_ground.tvec;
  return g;
}

GroundFromCamera FromBoardOnGround(const OpenCvExtrinsics& camera_from_board,
                                   const Eigen::Vector2d& board_origin_on_ground) {
  // p_c = R_cb p_b + t_cb and p_b = F (p_g - o): p_c = (R_cb F) p_g - R_cb F o + t_cb.
  const Eigen::Matrix3d r_cb = Rodrigues(camera_from_board.rvec);
  GroundFromCamera g;
  g.rotation = (r_cb * BoardFlip()).transpose();
  const Eigen::Vector3d origin(board_origin_on_ground.x(), board_origin_on_ground.y(), 0.0);
  g.translation = origin - g.rotation * camera_from_board.tvec;
  return g;
}

OpenCvExtrinsics ToBoardOnGround(const GroundFromCamera& ground_from_camera,
                                 const Eigen::Vector2d& board_origin_on_ground) {
  const Eigen::Matrix3d r_cb = ground_from_camera.rotation.transpose() * BoardFlip();
  const Eigen::Vector3d origin(board_origin_on_ground.x(), board_origin_on_ground.y(), 0.0);
  OpenCvExtrinsics e;
  e.rvec = RodriguesVector(r_cb);
  e.tvec = ground_from_camera.rotation.transpose() * (origin - ground_from_camera.translation);
  return e;
}

double RotationDifferenceDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * kRadToDeg;
}

}  // namespace groundcal
