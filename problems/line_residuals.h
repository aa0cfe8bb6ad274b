// Residuals of the image observations of ground lines, one functor each (Ceres' bundle-adjuster
// style): the line-point distance, the slope of a line through a measured vanishing point, and
// the vanishing point itself. Each is templated on a pose model of pose_models.h and whitened
// by 1/sigma (pixels).
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/jet.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "groundcal/projection.h"

namespace groundcal::problems {

// Signed pixel distance from an observed (undistorted) pixel to the predicted image of its
// ground line: the paper's slope constraint, one residual per point (geometry.md).
// Parameter blocks: pose A, pose B, the line's offset (1), intrinsics (fx, fy, cx, cy). The
// offset block is the line's shift from `nominal` (its offset in the dataset): the refinement's
// blocks are the shifts of the line groups (refine_problem.h); with nominal 0 it is the offset.
template <typename PoseModel>
class LinePointResidual {
 public:
  LinePointResidual(const PoseModel& model, const Eigen::Vector3d& direction,
                    const Eigen::Vector2d& pixel, double sigma, double nominal = 0.0)
      : model_(model),
        direction_(direction),
        pixel_(pixel),
        inv_sigma_(1.0 / sigma),
        nominal_(nominal) {}

  template <typename T>
  bool operator()(const T* pose_a, const T* pose_b, const T* offset, const T* intrinsics,
                  T* residual) const {
    Eigen::Matrix<T, 3, 3> rotation;
    Eigen::Matrix<T, 3, 1> centre;
    model_(pose_a, pose_b, &rotation, &centre);
    residual[0] =
        T(inv_sigma_) * SignedPixelDistance(GroundLineImage(rotation, centre, direction_,
                                                            T(nominal_) + offset[0], intrinsics),
                                            pixel_);
    return true;
  }

  static ceres::CostFunction* Create(const PoseModel& model, const Eigen::Vector3d& direction,
                                     const Eigen::Vector2d& pixel, double sigma,
                                     double nominal = 0.0) {
    return new ceres::AutoDiffCostFunction<LinePointResidual, 1, PoseModel::kBlockA,
                                           PoseModel::kBlockB, 1, 4>(
        new LinePointResidual(model, direction, pixel, sigma, nominal));
  }

 private:
  PoseModel model_;
  Eigen::Vector3d direction_;
  Eigen::Vector2d pixel_;
  double inv_sigma_;
  double nominal_;
};

// The image of one ground line under a frame's parameter blocks (pose A, pose B, the line's
// offset, intrinsics), with its derivatives by all of their numbers, computed once for a set of
// parameter values and shared by the points of the line (SharedLinePointResidual): the pose
// and the image line, most of a point's cost, are not redone per point. Ceres evaluates the
// points of a line at the same values one after another (and from several threads), so the
// last values and their line are kept under a mutex.
template <typename PoseModel>
class LineImage {
 public:
  static constexpr int kSize = PoseModel::kBlockA + PoseModel::kBlockB + 1 + 4;
  using Jacobian = Eigen::Matrix<double, 3, kSize, Eigen::RowMajor>;

  LineImage(const PoseModel& model, const Eigen::Vector3d& direction, double nominal = 0.0)
      : model_(model), direction_(direction), nominal_(nominal) {}

  // The homogeneous image line at the blocks' values and its 3 x kSize Jacobian (columns in
  // block order).
  void Evaluate(double const* const* parameters, Eigen::Vector3d* line, Jacobian* jacobian) const {
    std::array<double, kSize> key;
    int k = 0;
    for (int b = 0; b < 4; ++b) {
      for (int i = 0; i < kBlockSizes[b]; ++i) key[k++] = parameters[b][i];
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (!valid_ || key != key_) {
      using Jet = ceres::Jet<double, kSize>;
      std::array<Jet, kSize> x;
      for (int i = 0; i < kSize; ++i) x[i] = Jet(key[i], i);
      const Jet* a = x.data();
      const Jet* b = a + PoseModel::kBlockA;
      const Jet* offset = b + PoseModel::kBlockB;
      const Jet* intrinsics = offset + 1;
      Eigen::Matrix<Jet, 3, 3> rotation;
      Eigen::Matrix<Jet, 3, 1> centre;
      model_(a, b, &rotation, &centre);
      const Eigen::Matrix<Jet, 3, 1> l =
          GroundLineImage(rotation, centre, direction_, *offset + nominal_, intrinsics);
      for (int r = 0; r < 3; ++r) {
        line_[r] = l[r].a;
        jacobian_.row(r) = l[r].v.transpose();
      }
      key_ = key;
      valid_ = true;
    }
    *line = line_;
    *jacobian = jacobian_;
  }

  static constexpr int kBlockSizes[4] = {PoseModel::kBlockA, PoseModel::kBlockB, 1, 4};

 private:
  PoseModel model_;
  Eigen::Vector3d direction_;
  double nominal_;
  mutable std::mutex mutex_;
  mutable bool valid_ = false;
  mutable std::array<double, kSize> key_{};
  mutable Eigen::Vector3d line_;
  mutable Jacobian jacobian_;
};

// LinePointResidual with the line's image shared by the points of a line (LineImage): the same
// residual and derivatives (up to rounding), one block per point so that a robust loss acts on
// each point, at a fraction of the cost.
template <typename PoseModel>
class SharedLinePointResidual
    : public ceres::SizedCostFunction<1, PoseModel::kBlockA, PoseModel::kBlockB, 1, 4> {
 public:
  SharedLinePointResidual(std::shared_ptr<const LineImage<PoseModel>> line,
                          const Eigen::Vector2d& pixel, double sigma)
      : line_(std::move(line)), pixel_(pixel), inv_sigma_(1.0 / sigma) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    Eigen::Vector3d l;
    typename LineImage<PoseModel>::Jacobian dl;
    line_->Evaluate(parameters, &l, &dl);
    // r = w (l0 x + l1 y + l2) / n, n = sqrt(l0^2 + l1^2 + 1e-24), as SignedPixelDistance.
    const double n = std::sqrt(l[0] * l[0] + l[1] * l[1] + 1e-24);
    const double num = l[0] * pixel_.x() + l[1] * pixel_.y() + l[2];
    residuals[0] = inv_sigma_ * num / n;
    if (jacobians == nullptr) return true;
    const double n3 = n * n * n;
    const Eigen::RowVector3d dr_dl(inv_sigma_ * (pixel_.x() / n - num * l[0] / n3),
                                   inv_sigma_ * (pixel_.y() / n - num * l[1] / n3), inv_sigma_ / n);
    const Eigen::Matrix<double, 1, LineImage<PoseModel>::kSize> row = dr_dl * dl;
    int column = 0;
    for (int b = 0; b < 4; ++b) {
      const int size = LineImage<PoseModel>::kBlockSizes[b];
      if (jacobians[b] != nullptr) {
        for (int i = 0; i < size; ++i) jacobians[b][i] = row[column + i];
      }
      column += size;
    }
    return true;
  }

 private:
  std::shared_ptr<const LineImage<PoseModel>> line_;
  Eigen::Vector2d pixel_;
  double inv_sigma_;
};

// The same residual for all the points of one line in one block: the pose, the plane normal
// and the image line are computed once for the line instead of once per point, which is most
// of the cost. For the trivial loss only: a robust loss acts on a block's squared norm, so it
// needs one block per point. Same parameter blocks as LinePointResidual; one residual per
// point, in the order given.
template <typename PoseModel>
class LinePointsResidual {
 public:
  // All 15 parameters of a block in one pass of the dynamic autodiff.
  static constexpr int kStride = PoseModel::kBlockA + PoseModel::kBlockB + 1 + 4;

  LinePointsResidual(const PoseModel& model, const Eigen::Vector3d& direction,
                     std::vector<Eigen::Vector2d> pixels, double sigma, double nominal = 0.0)
      : model_(model),
        direction_(direction),
        pixels_(std::move(pixels)),
        inv_sigma_(1.0 / sigma),
        nominal_(nominal) {}

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    Eigen::Matrix<T, 3, 3> rotation;
    Eigen::Matrix<T, 3, 1> centre;
    model_(parameters[0], parameters[1], &rotation, &centre);
    const Eigen::Matrix<T, 3, 1> line = GroundLineImage(
        rotation, centre, direction_, T(nominal_) + parameters[2][0], parameters[3]);
    using std::sqrt;
    const T scale = T(inv_sigma_) / sqrt(line[0] * line[0] + line[1] * line[1] + T(1e-24));
    for (size_t k = 0; k < pixels_.size(); ++k) {
      residuals[k] = scale * (line[0] * pixels_[k].x() + line[1] * pixels_[k].y() + line[2]);
    }
    return true;
  }

  static ceres::CostFunction* Create(const PoseModel& model, const Eigen::Vector3d& direction,
                                     std::vector<Eigen::Vector2d> pixels, double sigma,
                                     double nominal = 0.0) {
    const int n = static_cast<int>(pixels.size());
    auto* cost = new ceres::DynamicAutoDiffCostFunction<LinePointsResidual, kStride>(
        new LinePointsResidual(model, direction, std::move(pixels), sigma, nominal));
    cost->AddParameterBlock(PoseModel::kBlockA);
    cost->AddParameterBlock(PoseModel::kBlockB);
    cost->AddParameterBlock(1);
    cost->AddParameterBlock(4);
    cost->SetNumResiduals(n);
    return cost;
  }

 private:
  PoseModel model_;
  Eigen::Vector3d direction_;
  std::vector<Eigen::Vector2d> pixels_;
  double inv_sigma_;
  double nominal_;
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
                const Eigen::Vector2d& pixel, const Eigen::Vector2d& vanishing_point, double sigma,
                double nominal = 0.0)
      : model_(model),
        direction_(direction),
        pixel_(pixel),
        vanishing_point_(vanishing_point),
        inv_sigma_(1.0 / sigma),
        nominal_(nominal) {}

  template <typename T>
  bool operator()(const T* pose_a, const T* pose_b, const T* offset, const T* intrinsics,
                  T* residual) const {
    using std::sqrt;
    Eigen::Matrix<T, 3, 3> rotation;
    Eigen::Matrix<T, 3, 1> centre;
    model_(pose_a, pose_b, &rotation, &centre);
    const Eigen::Matrix<T, 3, 1> line =
        GroundLineImage(rotation, centre, direction_, T(nominal_) + offset[0], intrinsics);
    const T norm = sqrt(line[0] * line[0] + line[1] * line[1] + T(1e-24));
    const Eigen::Vector2d d = pixel_ - vanishing_point_;
    residual[0] = T(inv_sigma_) * (line[0] * d.x() + line[1] * d.y()) / norm;
    return true;
  }

  static ceres::CostFunction* Create(const PoseModel& model, const Eigen::Vector3d& direction,
                                     const Eigen::Vector2d& pixel,
                                     const Eigen::Vector2d& vanishing_point, double sigma,
                                     double nominal = 0.0) {
    return new ceres::AutoDiffCostFunction<SlopeResidual, 1, PoseModel::kBlockA, PoseModel::kBlockB,
                                           1, 4>(
        new SlopeResidual(model, direction, pixel, vanishing_point, sigma, nominal));
  }

 private:
  PoseModel model_;
  Eigen::Vector3d direction_;
  Eigen::Vector2d pixel_;
  Eigen::Vector2d vanishing_point_;
  double inv_sigma_;
  double nominal_;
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
