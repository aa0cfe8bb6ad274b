// Residuals of the image observations of ground lines, one functor each (Ceres' bundle-adjuster
// style): the line-point distance, the slope of a line through a measured vanishing point, and
// the vanishing point itself. Each is templated on a pose model of pose_models.h and whitened
// by 1/sigma (pixels).
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/jet.h>
#include <ceres/loss_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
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
// offset shift, intrinsics) and its 3 x kSize Jacobian by all of their numbers (columns in block
// order), in one pass of jets: what a line's points share. Without the Jacobian (Value), in plain
// doubles; when only the pose blocks' columns are wanted (the shift and intrinsics held: the
// usual refinement, and the online calibrator), with jets of the pose blocks alone (the other
// columns are left at 0), a third less work.
template <typename PoseModel>
struct LineImageJacobian {
  static constexpr int kPoseSize = PoseModel::kBlockA + PoseModel::kBlockB;
  static constexpr int kSize = kPoseSize + 1 + 4;
  static constexpr int kBlockSizes[4] = {PoseModel::kBlockA, PoseModel::kBlockB, 1, 4};
  using Jacobian = Eigen::Matrix<double, 3, kSize, Eigen::RowMajor>;

  static void Evaluate(const PoseModel& model, const Eigen::Vector3d& direction, double nominal,
                       double const* const* parameters, Eigen::Vector3d* line, Jacobian* jacobian,
                       bool pose_only = false) {
    if (pose_only) {
      EvaluateWith<kPoseSize>(model, direction, nominal, parameters, line, jacobian);
      jacobian->template rightCols<kSize - kPoseSize>().setZero();
    } else {
      EvaluateWith<kSize>(model, direction, nominal, parameters, line, jacobian);
    }
  }

  static Eigen::Vector3d Value(const PoseModel& model, const Eigen::Vector3d& direction,
                               double nominal, double const* const* parameters) {
    Eigen::Matrix3d rotation;
    Eigen::Vector3d centre;
    model(parameters[0], parameters[1], &rotation, &centre);
    return GroundLineImage(rotation, centre, direction, parameters[2][0] + nominal, parameters[3]);
  }

 private:
  // Jets of the first `n` numbers (n = kPoseSize or kSize); the others are constants.
  template <int n>
  static void EvaluateWith(const PoseModel& model, const Eigen::Vector3d& direction, double nominal,
                           double const* const* parameters, Eigen::Vector3d* line,
                           Jacobian* jacobian) {
    using Jet = ceres::Jet<double, n>;
    std::array<Jet, kSize> x;
    int k = 0;
    for (int b = 0; b < 4; ++b) {
      for (int i = 0; i < kBlockSizes[b]; ++i, ++k) {
        x[k] = k < n ? Jet(parameters[b][i], k) : Jet(parameters[b][i]);
      }
    }
    const Jet* a = x.data();
    const Jet* pose_b = a + PoseModel::kBlockA;
    const Jet* shift = pose_b + PoseModel::kBlockB;
    const Jet* intrinsics = shift + 1;
    // The pose is the same for every line of a frame, whose blocks Ceres evaluates one after the
    // other (they share the frame's e-block): it is computed once for them, keyed on the pose
    // blocks' values and the model (the same numbers give the same jets).
    thread_local PoseCache<n> cache;
    if (!cache.Holds(model, parameters)) {
      model(a, pose_b, &cache.rotation, &cache.centre);
      cache.Keep(model, parameters);
    }
    const Eigen::Matrix<Jet, 3, 1> l =
        GroundLineImage(cache.rotation, cache.centre, direction, *shift + nominal, intrinsics);
    for (int r = 0; r < 3; ++r) {
      (*line)[r] = l[r].a;
      jacobian->row(r).template leftCols<n>() = l[r].v.transpose();
    }
  }

  // The last pose computed with jets of n numbers, and what it was computed from: the pose
  // blocks' values and the model's key (PoseModelKey), compared bit for bit.
  template <int n>
  struct PoseCache {
    bool valid = false;
    double values[kPoseSize];
    double key = 0.0;
    Eigen::Matrix<ceres::Jet<double, n>, 3, 3> rotation;
    Eigen::Matrix<ceres::Jet<double, n>, 3, 1> centre;

    bool Holds(const PoseModel& model, double const* const* parameters) const {
      const double k = PoseModelKey(model);
      if (!valid || std::memcmp(&key, &k, sizeof k) != 0) return false;
      return std::memcmp(values, parameters[0], sizeof(double) * PoseModel::kBlockA) == 0 &&
             std::memcmp(values + PoseModel::kBlockA, parameters[1],
                         sizeof(double) * PoseModel::kBlockB) == 0;
    }
    void Keep(const PoseModel& model, double const* const* parameters) {
      key = PoseModelKey(model);
      std::memcpy(values, parameters[0], sizeof(double) * PoseModel::kBlockA);
      std::memcpy(values + PoseModel::kBlockA, parameters[1], sizeof(double) * PoseModel::kBlockB);
      valid = true;
    }
  };
};

// All the points of one line in one block of three residuals. Point k's whitened distance from
// the predicted image line l is r_k = p_k^T l / (s nu), p_k = (x_k, y_k, 1), nu = |(l0, l1)|, s
// the pixel sigma (as LinePointResidual), and with weights w_k the line's cost is
//   sum_k w_k r_k^2 = l^T M l / nu^2,   M = sum_k w_k p_k p_k^T / s^2,
// so the block's residual is F l / nu with F^T F = M (F = diag(sqrt(lambda)) V^T from M's
// eigenvectors: exact for any M >= 0). Its Jacobian (F / nu - (F l / nu) g^T / nu) dl/dtheta,
// g = (l0, l1, 0) / nu, gives the same gradient sum_k w_k r_k dr_k and the same Gauss-Newton
// matrix sum_k w_k dr_k^T dr_k as a residual per point (both reduce to M, M l and l^T M l), so
// the solution, the covariance and the frames' scores are those of a block per point, while
// Ceres handles three residuals per line instead of hundreds (a 300-frame drive: ~2000 lines,
// ~600 000 points). The pose and the line's image are computed once per line.
// A robust loss is applied by iteratively reweighted least squares (SolveProblem): SetWeights
// puts w_k = rho'(r_k^2) at the current values, the weights Ceres' own per-block loss gives a
// point for every loss refine offers (rho'' <= 0: its corrector is then sqrt(rho') on the
// residual and the Jacobian alone), so that at the fixed point the gradient, the normal equations
// and so the covariance are those of a block per point under the loss. RawResiduals gives the
// r_k (the pixel residuals: the noise, the inliers, the histogram).
class ReweightedLine {
 public:
  virtual ~ReweightedLine() = default;
  virtual int points() const = 0;
  // The whitened distances r_k (points() of them), unweighted.
  virtual void RawResiduals(double const* const* parameters, double* residuals) const = 0;
  // w_k = rho'(r_k^2) at these values (loss null: 1); returns sum_k rho(r_k^2), the points'
  // robust cost times two, and adds the block's squared norm under the weights it replaces,
  // sum_k w_k r_k^2, to `weighted` (when not null).
  virtual double SetWeights(double const* const* parameters, const ceres::LossFunction* loss,
                            double* weighted = nullptr) = 0;
};

template <typename PoseModel>
class LinePointsResidual
    : public ceres::SizedCostFunction<3, PoseModel::kBlockA, PoseModel::kBlockB, 1, 4>,
      public ReweightedLine {
 public:
  using Line = LineImageJacobian<PoseModel>;

  LinePointsResidual(const PoseModel& model, const Eigen::Vector3d& direction,
                     std::vector<Eigen::Vector2d> pixels, double sigma, double nominal = 0.0)
      : model_(model),
        direction_(direction),
        pixels_(std::move(pixels)),
        inv_sigma_(1.0 / sigma),
        nominal_(nominal) {
    Factor(std::vector<double>(pixels_.size(), 1.0));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (jacobians == nullptr) {
      const Eigen::Vector3d r = factor_ * ImageLine(parameters);
      for (int k = 0; k < 3; ++k) residuals[k] = r[k];
      return true;
    }
    Eigen::Vector3d l;
    typename Line::Jacobian dl;
    // The shift's and intrinsics' columns only when asked for (Ceres passes null for a block
    // held constant).
    const bool pose_only = jacobians[2] == nullptr && jacobians[3] == nullptr;
    Line::Evaluate(model_, direction_, nominal_, parameters, &l, &dl, pose_only);
    // nu as SignedPixelDistance's, kept off zero.
    const double nu = std::sqrt(l[0] * l[0] + l[1] * l[1] + 1e-24);
    const Eigen::Vector3d r = factor_ * l / nu;
    for (int k = 0; k < 3; ++k) residuals[k] = r[k];
    const Eigen::RowVector3d g(l[0] / nu, l[1] / nu, 0.0);
    const Eigen::Matrix3d dr_dl = (factor_ - r * g) / nu;
    const Eigen::Matrix<double, 3, Line::kSize> rows = dr_dl * dl;
    int column = 0;
    for (int b = 0; b < 4; ++b) {
      const int size = Line::kBlockSizes[b];
      if (jacobians[b] != nullptr) {
        for (int k = 0; k < 3; ++k) {
          for (int i = 0; i < size; ++i) jacobians[b][k * size + i] = rows(k, column + i);
        }
      }
      column += size;
    }
    return true;
  }

  int points() const override { return static_cast<int>(pixels_.size()); }

  void RawResiduals(double const* const* parameters, double* residuals) const override {
    Distances(ImageLine(parameters), residuals);
  }

  double SetWeights(double const* const* parameters, const ceres::LossFunction* loss,
                    double* weighted = nullptr) override {
    // l / nu: the image line scaled as the residuals divide it.
    const Eigen::Vector3d line = ImageLine(parameters);
    if (weighted != nullptr) *weighted += (factor_ * line).squaredNorm();
    std::vector<double> r(pixels_.size());
    Distances(line, r.data());
    double cost = 0.0;
    for (double& v : r) {
      double rho[3] = {v * v, 1.0, 0.0};
      if (loss != nullptr) loss->Evaluate(v * v, rho);
      cost += rho[0];
      v = rho[1];
    }
    Factor(r);
    return cost;
  }

 private:
  // The image line over nu.
  Eigen::Vector3d ImageLine(double const* const* parameters) const {
    const Eigen::Vector3d l = Line::Value(model_, direction_, nominal_, parameters);
    return l / std::sqrt(l[0] * l[0] + l[1] * l[1] + 1e-24);
  }

  // The points' whitened distances from the line over nu.
  void Distances(const Eigen::Vector3d& line, double* residuals) const {
    for (std::size_t k = 0; k < pixels_.size(); ++k) {
      residuals[k] = inv_sigma_ * (line[0] * pixels_[k].x() + line[1] * pixels_[k].y() + line[2]);
    }
  }

  // factor_ from M = sum_k w_k p_k p_k^T / s^2.
  void Factor(const std::vector<double>& weights) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < pixels_.size(); ++k) {
      const Eigen::Vector3d p(pixels_[k].x(), pixels_[k].y(), 1.0);
      m += weights[k] * p * p.transpose();
    }
    m *= inv_sigma_ * inv_sigma_;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m);
    factor_ =
        eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * eig.eigenvectors().transpose();
  }

  PoseModel model_;
  Eigen::Vector3d direction_;
  std::vector<Eigen::Vector2d> pixels_;
  double inv_sigma_;
  double nominal_;
  Eigen::Matrix3d factor_;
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
