// Residual of a ground point of known position (a marker, or one of situation e's six points):
// its observed pixel against the projection of (X, Y, 0) through the pose, in pixels (2
// residuals), templated on a pose model of pose_models.h and whitened by 1/sigma. Unlike the
// point-to-line residuals it says where along its line the point lies, so it observes the
// camera's X.
#pragma once

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>

#include "groundcal/projection.h"

namespace groundcal::problems {

// Parameter blocks: pose A, pose B, intrinsics (fx, fy, cx, cy).
template <typename PoseModel>
class GroundPointResidual {
 public:
  GroundPointResidual(const PoseModel& model, const Eigen::Vector2d& ground,
                      const Eigen::Vector2d& pixel, double sigma)
      : model_(model), ground_(ground), pixel_(pixel), inv_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* pose_a, const T* pose_b, const T* intrinsics, T* residual) const {
    Eigen::Matrix<T, 3, 3> rotation;
    Eigen::Matrix<T, 3, 1> centre;
    model_(pose_a, pose_b, &rotation, &centre);
    const Eigen::Matrix<T, 2, 1> q = GroundPointPixel(rotation, centre, ground_, intrinsics);
    residual[0] = T(inv_sigma_) * (q[0] - pixel_.x());
    residual[1] = T(inv_sigma_) * (q[1] - pixel_.y());
    return true;
  }

  static ceres::CostFunction* Create(const PoseModel& model, const Eigen::Vector2d& ground,
                                     const Eigen::Vector2d& pixel, double sigma) {
    return new ceres::AutoDiffCostFunction<GroundPointResidual, 2, PoseModel::kBlockA,
                                           PoseModel::kBlockB, 4>(
        new GroundPointResidual(model, ground, pixel, sigma));
  }

 private:
  PoseModel model_;
  Eigen::Vector2d ground_;  // (X, Y) in G, m
  Eigen::Vector2d pixel_;   // observed, undistorted
  double inv_sigma_;
};

}  // namespace groundcal::problems
