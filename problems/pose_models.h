// How the parameter blocks of a frame give the camera's pose R_gc, t: one class per parameter
// model, used as a policy by the residuals of line_residuals.h.
#pragma once

#include <ceres/rotation.h>

#include <Eigen/Core>

#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"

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

// Where each of the five numbers of a pose (PoseParameter) sits in the mount block and in a
// frame's body block: one table each, so that code indexes blocks by parameter and never by a
// literal. A body component carries the PoseParameter of the mount component it duplicates:
//   mount block: yaw, pitch, roll (rad), lateral, height (m);
//   body block:  pitch, roll (rad), heave (m) <-> height, heading (rad) <-> yaw, lateral (m).
// The layouts are kept as they were: in PoseParameter order the solver's sums run in another
// order, and the refined results move in their last digits (the sigma, through the numeric
// Jacobians of covariance.cc, by up to 2e-9 relative).
constexpr int kMountBlockIndex[kPoseParameterCount] = {0, 1, 2, 4, 3};
constexpr int kBodyBlockIndex[kPoseParameterCount] = {3, 0, 1, 2, 4};
constexpr int MountIndex(PoseParameter parameter) { return kMountBlockIndex[Index(parameter)]; }
constexpr int BodyIndex(PoseParameter parameter) { return kBodyBlockIndex[Index(parameter)]; }

// `mount`: one static mount (the camera's yaw, pitch, roll, height and lateral on the vehicle
// standing level; its X on the vehicle is the dataset's camera_position.x) shared by all frames,
// and per frame the body's motion (heading, pitch, roll, heave, lateral), angles in radians. The
// vehicle's reference point is the origin of G under it; the body turns about it:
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
    using P = PoseParameter;
    const Eigen::Matrix<T, 3, 3> r_mount = GroundFromCameraRotation(
        mount[MountIndex(P::kYaw)], mount[MountIndex(P::kPitch)], mount[MountIndex(P::kRoll)]);
    const Eigen::Matrix<T, 3, 3> r_body = VehicleRotation(
        body[BodyIndex(P::kYaw)], body[BodyIndex(P::kPitch)], body[BodyIndex(P::kRoll)]);
    const Eigen::Matrix<T, 3, 1> t_mount(T(camera_x), mount[MountIndex(P::kLateral)],
                                         mount[MountIndex(P::kHeight)]);
    *rotation = r_body * r_mount;
    *t = Eigen::Matrix<T, 3, 1>(T(0), body[BodyIndex(P::kLateral)], body[BodyIndex(P::kHeight)]) +
         r_body * t_mount;
  }
};

// What a model's pose depends on besides its blocks' values, for a cache of poses
// (LineImageJacobian): nothing, or the camera's X.
inline double PoseModelKey(const PerFramePose&) { return 0.0; }
inline double PoseModelKey(const MountPose& model) { return model.camera_x; }

}  // namespace groundcal::problems
