// Priors: the line groups' shifts from their measured offsets, temporal smoothness between
// consecutive frames, and the zero-mean motion prior of the mount model. Whitened by 1/sigma stored
// in the functor; a weight of 0 switches a component off.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "groundcal/pose.h"
#include "pose_models.h"

namespace groundcal::problems {

// A line group's shift from its measured offsets, of sigma offset_sigma: shift / sigma.
class OffsetPrior {
 public:
  explicit OffsetPrior(double sigma) : inv_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* shift, T* residual) const {
    residual[0] = T(inv_sigma_) * shift[0];
    return true;
  }

  static ceres::CostFunction* Create(double sigma) {
    return new ceres::AutoDiffCostFunction<OffsetPrior, 1, 1>(new OffsetPrior(sigma));
  }

 private:
  double inv_sigma_;
};

// Weights 1 / (sigma sqrt(dt)) of a random-walk prior between two frames dt apart, for five
// components; a sigma of 0 gives a weight of 0 (that component is not smoothed).
inline std::array<double, 5> RandomWalkWeights(const std::array<double, 5>& sigma_per_sqrt_s,
                                               double dt) {
  std::array<double, 5> w{};
  for (int i = 0; i < 5; ++i) {
    w[i] = sigma_per_sqrt_s[i] > 0.0 ? 1.0 / (sigma_per_sqrt_s[i] * std::sqrt(dt)) : 0.0;
  }
  return w;
}

// Temporal smoothness of per-frame poses: the turn from one frame to the next, and the change of
// height and lateral, each times its weight (RandomWalkWeights). The turn is the logarithm of the
// relative rotation R0^T R1 (its angle-axis vector, radians), taken apart along the camera's own
// axes as the pose's angles are defined (geometry.md): yaw about its up axis, pitch about its
// left axis, roll about its optical axis. For a level camera that is the change of yaw, pitch and
// roll to first order; unlike their differences it has no singularity (Euler angles have one at
// pitch +-90, a camera looking straight down: a turn of 0.01 deg through it flipped yaw and roll
// by 180 deg, and their derivatives were 0/0 there). Yaw's axis is the camera's, not G's Z: for a
// camera pitched by p, a turn about Z counts cos(p) of it as yaw and sin(p) as roll.
class PoseTemporalResidual {
 public:
  explicit PoseTemporalResidual(const std::array<double, 5>& weights) : weights_(weights) {}

  template <typename T>
  bool operator()(const T* q0, const T* t0, const T* q1, const T* t1, T* residual) const {
    // q0^-1 q1 (unit quaternions, w first): R0^T R1, in the camera axes of frame 0.
    const T q0_inverse[4] = {q0[0], -q0[1], -q0[2], -q0[3]};
    T relative[4];
    ceres::QuaternionProduct(q0_inverse, q1, relative);
    T turn[3];  // about the camera's x (right), y (down), z (optical axis)
    ceres::QuaternionToAngleAxis(relative, turn);
    residual[0] = T(weights_[0]) * -turn[1];  // yaw: about the camera's up axis, -y
    residual[1] = T(weights_[1]) * turn[0];   // pitch, up positive: about x (right-handed)
    residual[2] = T(weights_[2]) * turn[2];   // roll: about the optical axis
    residual[3] = T(weights_[3]) * (t1[2] - t0[2]);
    residual[4] = T(weights_[4]) * (t1[1] - t0[1]);
    return true;
  }

  static ceres::CostFunction* Create(const std::array<double, 5>& weights) {
    return new ceres::AutoDiffCostFunction<PoseTemporalResidual, 5, 4, 3, 4, 3>(
        new PoseTemporalResidual(weights));
  }

 private:
  std::array<double, 5> weights_;
};

// Temporal smoothness of the body motion of the mount model (its five numbers in the body
// block's order, pose_models.h), each times its weight.
class BodyTemporalResidual {
 public:
  explicit BodyTemporalResidual(const std::array<double, 5>& weights) : weights_(weights) {}

  template <typename T>
  bool operator()(const T* b0, const T* b1, T* residual) const {
    for (int i = 0; i < 5; ++i) residual[i] = T(weights_[i]) * (b1[i] - b0[i]);
    return true;
  }

  static ceres::CostFunction* Create(const std::array<double, 5>& weights) {
    return new ceres::AutoDiffCostFunction<BodyTemporalResidual, 5, 5, 5>(
        new BodyTemporalResidual(weights));
  }

 private:
  std::array<double, 5> weights_;
};

// The mount model's zero-mean prior on a frame's body motion (suspension travel, and optionally
// heading and lateral wander): body[i] * weight[i], weight = 1 / sigma or 0 (no prior), in the
// body block's order (pose_models.h).
class MotionPrior {
 public:
  explicit MotionPrior(const std::array<double, 5>& weights) : weights_(weights) {}

  template <typename T>
  bool operator()(const T* body, T* residual) const {
    for (int i = 0; i < 5; ++i) residual[i] = T(weights_[i]) * body[i];
    return true;
  }

  static ceres::CostFunction* Create(const std::array<double, 5>& weights) {
    return new ceres::AutoDiffCostFunction<MotionPrior, 5, 5>(new MotionPrior(weights));
  }

 private:
  std::array<double, 5> weights_;
};

}  // namespace groundcal::problems
