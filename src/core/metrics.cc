#include "groundcal/metrics.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "groundcal/error.h"
#include "groundcal/projection.h"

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
  // The residuals as a function of the five numbers (deg, m); central differences with steps
  // small enough that their error (~1e-10 relative) is far below anything a test compares.
  const auto residuals = [&](const Eigen::Matrix<double, 5, 1>& q) {
    GroundPose p = truth;
    p.yaw = q[0];
    p.pitch = q[1];
    p.roll = q[2];
    p.height = q[3];
    p.lateral = q[4];
    const GroundFromCamera g = GroundFromCamera::FromPose(p);
    std::vector<double> r;
    for (const LineSetView& view : views) {
      const Eigen::Vector3d u = GroundDirection(view.direction_deg);
      for (size_t k = 0; k < view.points.size(); ++k) {
        const Eigen::Vector3d line = ImageOfGroundLine(K, g, u, view.offsets[k]);
        for (const auto& pixel : view.points[k]) r.push_back(SignedDistanceToLine(line, pixel));
      }
    }
    return Eigen::Map<Eigen::VectorXd>(r.data(), r.size()).eval();
  };
  Eigen::Matrix<double, 5, 1> q0;
  q0 << truth.yaw, truth.pitch, truth.roll, truth.height, truth.lateral;
  const Eigen::VectorXd r0 = residuals(q0);
  Eigen::MatrixXd J(r0.size(), 5);
  const double steps[5] = {1e-5, 1e-5, 1e-5, 1e-7, 1e-7};
  for (int i = 0; i < 5; ++i) {
    Eigen::Matrix<double, 5, 1> plus = q0, minus = q0;
    plus[i] += steps[i];
    minus[i] -= steps[i];
    J.col(i) = (residuals(plus) - residuals(minus)) / (2.0 * steps[i]);
  }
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
