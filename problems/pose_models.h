// How the parameter blocks of a frame give the camera's pose R_gc, t: one class per parameter
// model, used as a policy by the residuals of line_residuals.h.
#pragma once

#include <ceres/rotation.h>

#include <Eigen/Core>

#include "groundcal/pose.h"

namespace groundcal::problems {

// `per_frame`: each frame has its own rotation, a unit quaternion (w, x, y, z) of R_gc on
// ceres::QuaternionManifold, and its optical centre t = (x, lateral, height) in G.
struct PerFramePose {
  static constexpr int kBlockA = 4;  // quaternion of R_gc
  static constexpr int kBlockB = 3;  // optical centre in G

  template <typename T>
  void operator()(const T* quaternion, const T* centre, Eigen::Matrix<T, 3, 3>* rotation,
                  Eigen::Matrix<T, 3, 1>* t) const {
    T r[9];
    ceres::QuaternionToRotation(quaternion, r);  // row-major
    *rotation = Eigen::Map<const Eigen::Matrix<T, 3, 3, Eigen::RowMajor>>(r);
    *t = Eigen::Map<const Eigen::Matrix<T, 3, 1>>(centre);
  }
};

// Indices of the mount block: the camera's pose on the vehicle standing level on flat ground.
enum MountIndex { kMountYaw = 0, kMountPitch, kMountRoll, kMountLateral, kMountHeight };
// Indices of a frame's body block: the vehicle's motion against the ground.
enum BodyIndex { kBodyPitch = 0, kBodyRoll, kBodyHeave, kBodyHeading, kBodyLateral };

// `mount`: one static mount (yaw, pitch, roll in radians, lateral, height; the camera's X on the
// vehicle is the dataset's camera_position.x) shared by all frames, and per frame the body's
// motion (pitch, roll in radians, heave, heading in radians, lateral). The vehicle's reference
// point is the origin of G under it; the body turns about it:
//   R_gc = R_body R_mount,   t = (0, lateral, heave) + R_body (x, mount lateral, mount height),
//   R_body = VehicleRotation(heading, pitch, roll).
// Euler angles keep the mount's five numbers separable for the gauge (see refine.h); they are
// fine for any mount pitch short of +-90 deg.
struct MountPose {
  static constexpr int kBlockA = 5;  // mount
  static constexpr int kBlockB = 5;  // body

  double camera_x = 0.0;  // the camera's X on the vehicle, m

  template <typename T>
  void operator()(const T* mount, const T* body, Eigen::Matrix<T, 3, 3>* rotation,
                  Eigen::Matrix<T, 3, 1>* t) const {
    const Eigen::Matrix<T, 3, 3> r_mount =
        GroundFromCameraRotation(mount[kMountYaw], mount[kMountPitch], mount[kMountRoll]);
    const Eigen::Matrix<T, 3, 3> r_body =
        VehicleRotation(body[kBodyHeading], body[kBodyPitch], body[kBodyRoll]);
    const Eigen::Matrix<T, 3, 1> t_mount(T(camera_x), mount[kMountLateral], mount[kMountHeight]);
    *rotation = r_body * r_mount;
    *t = Eigen::Matrix<T, 3, 1>(T(0), body[kBodyLateral], body[kBodyHeave]) + r_body * t_mount;
  }
};

}  // namespace groundcal::problems
