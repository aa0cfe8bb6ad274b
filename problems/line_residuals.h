// Residuals of the image observations of ground lines, one functor each (Ceres' bundle-adjuster
// style): the line-point distance, the slope of a line through a measured vanishing point, and
// the vanishing point itself. Each is templated on a pose model of pose_models.h and whitened
// by 1/sigma (pixels).
#pragma once

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>

#include "groundcal/projection.h"

namespace groundcal::problems {

// Signed pixel distance from an observed (undistorted) pixel to the predicted image of its
// ground line: the paper's slope constraint, one residual per point (geometry.md).
// Parameter blocks: pose A, pose B, the line's offset (1), intrinsics (fx, fy, cx, cy).
template <typename PoseModel>
class LinePointResidual {
 public:
  LinePointResidual(const PoseModel& model, const Eigen::Vector3d& direction,
                    const Eigen::Vector2d& pixel, double sigma)
      : model_(model), direction_(direction), pixel_(pixel), inv_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* pose_a, const T* pose_b, const T* offset, const T* intrinsics,
                  T* residual) const {
    Eigen::Matrix<T, 3, 3> rotation;
    Eigen::Matrix<T, 3, 1> centre;
    model_(pose_a, pose_b, &rotation, &centre);
    const Eigen::Matrix<T, 3, 1> n = GroundLinePlaneNormal(rotation, centre, direction_, offset[0]);
    residual[0] = T(inv_sigma_) * SignedPixelDistance(PixelLineOfNormal(n, intrinsics), pixel_);
    return true;
  }

  static ceres::CostFunction* Create(const PoseModel& model, const Eigen::Vector3d& direction,
                                     const Eigen::Vector2d& pixel, double sigma) {
    return new ceres::AutoDiffCostFunction<LinePointResidual, 1, PoseModel::kBlockA,
                                           PoseModel::kBlockB, 1, 4>(
        new LinePointResidual(model, direction, pixel, sigma));
  }

 private:
  PoseModel model_;
  Eigen::Vector3d direction_;
  Eigen::Vector2d pixel_;
  double inv_sigma_;
};

// A line observed as one point plus the set's measured vanishing point (situation a): the
// direction from the vanishing point to the point, against the predicted line's direction. The
// residual is the sine of the angle between them times the point's distance from the vanishing
// point: the pixel distance of the point from the line through the measured vanishing point
// with the predicted direction, so that it shares the pixel scale of the other residuals.
template <typename PoseModel>
class SlopeResidual {
 public:
  SlopeResidual(const PoseModel& model, const Eigen::Vector3d& direction,
                const Eigen::Vector2d& pixel, const Eigen::Vector2d& vanishing_point, double sigma)
      : model_(model),
        direction_(direction),
        pixel_(pixel),
        vanishing_point_(vanishing_point),
        inv_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* pose_a, const T* pose_b, const T* offset, const T* intrinsics,
                  T* residual) const {
    using std::sqrt;
    Eigen::Matrix<T, 3, 3> rotation;
    Eigen::Matrix<T, 3, 1> centre;
    model_(pose_a, pose_b, &rotation, &centre);
    const Eigen::Matrix<T, 3, 1> line = PixelLineOfNormal(
        GroundLinePlaneNormal(rotation, centre, direction_, offset[0]), intrinsics);
    const T norm = sqrt(line[0] * line[0] + line[1] * line[1] + T(1e-24));
    const Eigen::Vector2d d = pixel_ - vanishing_point_;
    residual[0] = T(inv_sigma_) * (line[0] * d.x() + line[1] * d.y()) / norm;
    return true;
  }

  static ceres::CostFunction* Create(const PoseModel& model, const Eigen::Vector3d& direction,
                                     const Eigen::Vector2d& pixel,
                                     const Eigen::Vector2d& vanishing_point, double sigma) {
    return new ceres::AutoDiffCostFunction<SlopeResidual, 1, PoseModel::kBlockA, PoseModel::kBlockB,
                                           1, 4>(
        new SlopeResidual(model, direction, pixel, vanishing_point, sigma));
  }

 private:
  PoseModel model_;
  Eigen::Vector3d direction_;
  Eigen::Vector2d pixel_;
  Eigen::Vector2d vanishing_point_;
  double inv_sigma_;
};

// A measured vanishing point of a line set against the predicted one, in pixels (2 residuals).
// Parameter blocks: pose A, pose B, intrinsics.
template <typename PoseModel>
class VanishingPointResidual {
 public:
  VanishingPointResidual(const PoseModel& model, const Eigen::Vector3d& direction,
                         const Eigen::Vector2d& vanishing_point, double sigma)
      : model_(model),
        direction_(direction),
        vanishing_point_(vanishing_point),
        inv_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* pose_a, const T* pose_b, const T* intrinsics, T* residual) const {
    Eigen::Matrix<T, 3, 3> rotation;
    Eigen::Matrix<T, 3, 1> centre;
    model_(pose_a, pose_b, &rotation, &centre);
    const Eigen::Matrix<T, 2, 1> v = VanishingPixel(rotation, direction_, intrinsics);
    residual[0] = T(inv_sigma_) * (v[0] - vanishing_point_.x());
    residual[1] = T(inv_sigma_) * (v[1] - vanishing_point_.y());
    return true;
  }

  static ceres::CostFunction* Create(const PoseModel& model, const Eigen::Vector3d& direction,
                                     const Eigen::Vector2d& vanishing_point, double sigma) {
    return new ceres::AutoDiffCostFunction<VanishingPointResidual, 2, PoseModel::kBlockA,
                                           PoseModel::kBlockB, 4>(
        new VanishingPointResidual(model, direction, vanishing_point, sigma));
  }

 private:
  PoseModel model_;
  Eigen::Vector3d direction_;
  Eigen::Vector2d vanishing_point_;
  double inv_sigma_;
};

}  // namespace groundcal::problems
