#include "groundcal/metrics.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>

#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/projection.h"
#include "unsupported/Eigen/AutoDiff"

namespace groundcal {

PoseError PoseDifference(const GroundPose& estimate, const GroundPose& truth) {
  PoseError e;
  e.yaw = std::remainder(estimate.yaw - truth.yaw, 360.0);
  e.pitch = estimate.pitch - truth.pitch;
  e.roll = std::remainder(estimate.roll - truth.roll, 360.0);
  e.height = estimate.height - truth.height;
  e.lateral = estimate.lateral - truth.lateral;
  return e;
}

std::vector<GroundPointError> GroundPointErrors(const Eigen::Matrix3d& K, const GroundPose& truth,
                                                const GroundPose& estimate, double camera_x,
                                                const GroundPointOptions& options) {
  const GroundFromCamera true_pose = GroundFromCamera::FromPose(truth, camera_x);
  const GroundFromCamera est_pose = GroundFromCamera::FromPose(estimate, camera_x);
  std::vector<GroundPointError> out;
  for (int k = 0; k < options.count; ++k) {
    const double t = options.count > 1 ? static_cast<double>(k) / (options.count - 1) : 0.0;
    const double x =
        true_pose.translation.x() + options.x_near + t * (options.x_far - options.x_near);
    const Eigen::Vector2d ground(x, options.y);
    const auto pixel = ProjectGroundPoint(K, true_pose, ground);
    if (!pixel) continue;
    GroundPointError e;
    e.x = x;
    const auto back = BackProjectToGround(K, est_pose, *pixel);
    if (back) {
      const Eigen::Vector3d d = *back - Eigen::Vector3d(ground.x(), ground.y(), 0.0);
      e.ok = true;
      e.error = d.norm();
      e.paper_eq17 = d.norm() / 3.0;
    }
    out.push_back(e);
  }
  return out;
}

Eigen::Matrix<double, 5, 5> CramerRaoBound(const Eigen::Matrix3d& K, const GroundPose& truth,
                                           const std::vector<LineSetView>& views, double sigma) {
  // The exact Jacobian of the point-to-line residuals with respect to the five numbers (deg, m),
  // by forward-mode automatic differentiation of the one templated line image (projection.h).
  using Scalar = Eigen::AutoDiffScalar<Eigen::Matrix<double, 5, 1>>;
  std::array<Scalar, 5> q;
  for (const PoseParameter p : kAllPoseParameters) {
    q[Index(p)] = Scalar(Get(truth, p), 5, Index(p));
  }
  const Scalar to_rad(kDegToRad);
  const Eigen::Matrix<Scalar, 3, 3> rotation = GroundFromCameraRotation<Scalar>(
      q[Index(PoseParameter::kYaw)] * to_rad, q[Index(PoseParameter::kPitch)] * to_rad,
      q[Index(PoseParameter::kRoll)] * to_rad);
  const Eigen::Matrix<Scalar, 3, 1> centre(Scalar(truth.x.value_or(0.0)),
                                           q[Index(PoseParameter::kLateral)],
                                           q[Index(PoseParameter::kHeight)]);
  const Scalar intrinsics[4] = {Scalar(K(0, 0)), Scalar(K(1, 1)), Scalar(K(0, 2)), Scalar(K(1, 2))};
  std::vector<Eigen::Matrix<double, 1, 5>> rows;
  for (const LineSetView& view : views) {
    const Eigen::Vector3d u = GroundDirection(view.direction_deg);
    for (size_t k = 0; k < view.points.size(); ++k) {
      const Eigen::Matrix<Scalar, 3, 1> line =
          GroundLineImage(rotation, centre, u, Scalar(view.offsets[k]), intrinsics);
      for (const auto& pixel : view.points[k]) {
        rows.push_back(SignedPixelDistance(line, pixel).derivatives().transpose());
      }
    }
  }
  Eigen::MatrixXd J(rows.size(), 5);
  for (size_t r = 0; r < rows.size(); ++r) J.row(r) = rows[r];
  const Eigen::Matrix<double, 5, 5> info = J.transpose() * J;
  Eigen::FullPivLU<Eigen::Matrix<double, 5, 5>> lu(info);
  if (lu.rank() < 5 || lu.rcond() < 1e-14) {
    throw DegenerateError("the pose is not observable from these points: J^T J is singular");
  }
  return sigma * sigma * lu.inverse();
}

ErrorStats ComputeStats(const std::vector<double>& values) {
  ErrorStats s;
  s.count = static_cast<int>(values.size());
  if (values.empty()) return s;
  std::vector<double> abs_values;
  double sum = 0.0, sum_sq = 0.0;
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
    abs_values.push_back(std::abs(v));
  }
  std::sort(abs_values.begin(), abs_values.end());
  const auto quantile = [&](double q) {
    const double pos = q * (abs_values.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(pos));
    const size_t hi = std::min(lo + 1, abs_values.size() - 1);
    return abs_values[lo] + (pos - lo) * (abs_values[hi] - abs_values[lo]);
  };
  s.mean = sum / values.size();
  s.rms = std::sqrt(sum_sq / values.size());
  s.median = quantile(0.5);
  s.p95 = quantile(0.95);
  s.max = abs_values.back();
  return s;
}

}  // namespace groundcal
