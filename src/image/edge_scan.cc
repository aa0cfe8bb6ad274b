// Sub-pixel edge points along a predicted image line, and their consensus fit
// (detect_internal.h): what the markings detector and the band search measure a line with.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "detect_internal.h"
#include "groundcal/camera.h"
#include "groundcal/line_fit.h"
#include "groundcal/projection.h"

namespace groundcal::internal {

std::vector<Eigen::Vector2d> EdgePoints(const cv::Mat& grey, const CameraIntrinsics& camera,
                                        const Eigen::Vector3d& line, int sign_along_scan,
                                        const std::vector<Eigen::Vector3d>& neighbours,
                                        const std::vector<Eigen::Vector3d>* ridge_edges,
                                        const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                                        double min_gradient, double half_width_px,
                                        double min_half_width_px) {
  const bool along_rows = std::abs(line.x()) >= std::abs(line.y());
  // The undistorted line sampled between `from` and `to` (its ends on the line), distorted.
  const double span = (to - from).norm();
  const int samples = std::max(2, static_cast<int>(span / 4.0));
  std::vector<Eigen::Vector2d> ideal;
  for (int k = 0; k <= samples; ++k) ideal.push_back(from + (to - from) * (double(k) / samples));
  const std::vector<Eigen::Vector2d> raw = DistortPixels(camera, ideal);
  // Lines at the same samples, on the same scan line (row or column), raw.
  const auto on_scan = [&](const std::vector<Eigen::Vector3d>& lines) {
    std::vector<std::vector<Eigen::Vector2d>> out;
    for (const Eigen::Vector3d& n : lines) {
      std::vector<Eigen::Vector2d> points;
      for (const Eigen::Vector2d& p : ideal) {
        // The neighbour's point on the same scan line (row or column) as p.
        if (along_rows) {
          if (std::abs(n.x()) < 1e-12) {
            points.clear();
            break;
          }
          points.emplace_back(-(n.y() * p.y() + n.z()) / n.x(), p.y());
        } else {
          if (std::abs(n.y()) < 1e-12) {
            points.clear();
            break;
          }
          points.emplace_back(p.x(), -(n.x() * p.x() + n.z()) / n.y());
        }
      }
      if (!points.empty()) out.push_back(DistortPixels(camera, points));
    }
    return out;
  };
  const std::vector<std::vector<Eigen::Vector2d>> raw_neighbours = on_scan(neighbours);
  std::vector<std::vector<Eigen::Vector2d>> raw_edges;
  if (ridge_edges) {
    raw_edges = on_scan(*ridge_edges);
    if (raw_edges.size() != 2) return {};
  }
  std::vector<Eigen::Vector2d> out;
  const int width = grey.cols, height = grey.rows;
  auto value = [&](int i, int j) { return static_cast<double>(grey.at<std::uint8_t>(j, i)); };
  // Scan every integer row (or column) between consecutive raw samples.
  for (int k = 0; k + 1 < static_cast<int>(raw.size()); ++k) {
    const Eigen::Vector2d p = raw[k], q = raw[k + 1];
    const double s0 = along_rows ? p.y() : p.x(), s1 = along_rows ? q.y() : q.x();
    if (s1 == s0) continue;
    // Half-open, so that a row (column) at a sample is scanned once.
    const int first = static_cast<int>(std::ceil(std::min(s0, s1)));
    const int last = static_cast<int>(std::ceil(std::max(s0, s1))) - 1;
    for (int s = first; s <= last; ++s) {
      const double f = (s - s0) / (s1 - s0);
      const double centre = along_rows ? p.x() + f * (q.x() - p.x()) : p.y() + f * (q.y() - p.y());
      // Half-width: half_width_px, less where a neighbour comes closer.
      double half = half_width_px;
      for (const auto& nb : raw_neighbours) {
        const Eigen::Vector2d np = nb[k] + f * (nb[k + 1] - nb[k]);
        const double d = std::abs((along_rows ? np.x() : np.y()) - centre);
        half = std::min(half, 0.5 * d - 0.5);
      }
      if (half < min_half_width_px) continue;
      if (ridge_edges) {
        // The ridge only where the marking's edges are too close to be told apart (4 px).
        const Eigen::Vector2d a = raw_edges[0][k] + f * (raw_edges[0][k + 1] - raw_edges[0][k]);
        const Eigen::Vector2d b = raw_edges[1][k] + f * (raw_edges[1][k + 1] - raw_edges[1][k]);
        if (std::abs(along_rows ? a.x() - b.x() : a.y() - b.y()) >= 4.0) continue;
      }
      const int lo = static_cast<int>(std::floor(centre - half));
      const int hi = static_cast<int>(std::ceil(centre + half));
      const int limit = along_rows ? width : height;
      if (lo < 2 || hi > limit - 3 || s < 0 || s >= (along_rows ? height : width)) continue;
      double best = 0.0;
      int at = -1;
      // An edge: the gradient along the scan; a ridge: the grey level itself.
      auto gradient = [&](int u) {
        if (ridge_edges) return along_rows ? value(u, s) : value(s, u);
        return along_rows ? 0.5 * (value(u + 1, s) - value(u - 1, s))
                          : 0.5 * (value(s, u + 1) - value(s, u - 1));
      };
      double least = std::numeric_limits<double>::infinity();
      best = -std::numeric_limits<double>::infinity();
      for (int u = lo; u <= hi; ++u) {
        const double g = sign_along_scan * gradient(u);
        least = std::min(least, g);
        if (g > best) {
          best = g;
          at = u;
        }
      }
      if (at <= lo || at >= hi) continue;
      if (ridge_edges ? best - least < 2.0 * min_gradient : best < min_gradient) continue;
      const double gm = sign_along_scan * gradient(at - 1), gp = sign_along_scan * gradient(at + 1);
      const double curvature = gm - 2.0 * best + gp;
      if (!(curvature < 0.0)) continue;
      const double delta = 0.5 * (gm - gp) / curvature;
      if (std::abs(delta) > 1.0) continue;
      out.push_back(along_rows ? Eigen::Vector2d(at + delta, s) : Eigen::Vector2d(s, at + delta));
    }
  }
  return out;
}

std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> ScanExtent(
    const Eigen::Vector3d& line, const std::optional<Eigen::Vector2d>& vanishing_pixel,
    const CameraIntrinsics& camera, const Eigen::Vector2d& down, double margin_px) {
  const double w = camera.width - 1.0, h = camera.height - 1.0;
  std::vector<Eigen::Vector2d> hits;
  const Eigen::Vector3d borders[4] = {{1, 0, 0}, {1, 0, -w}, {0, 1, 0}, {0, 1, -h}};
  for (const Eigen::Vector3d& b : borders) {
    const Eigen::Vector3d x = line.cross(b);
    if (std::abs(x.z()) < 1e-12) continue;
    const Eigen::Vector2d p(x.x() / x.z(), x.y() / x.z());
    if (p.x() >= -1e-6 && p.x() <= w + 1e-6 && p.y() >= -1e-6 && p.y() <= h + 1e-6)
      hits.push_back(p);
  }
  if (hits.size() < 2) return std::nullopt;
  Eigen::Vector2d a = hits[0], b = hits[1];
  for (const auto& p : hits)
    if ((p - a).norm() > (b - a).norm()) b = p;
  if (!vanishing_pixel) return std::make_pair(a, b);
  // Heights below the horizon of both ends; keep the part below the margin.
  const Eigen::Vector2d v = *vanishing_pixel;
  double da = (a - v).dot(down), db = (b - v).dot(down);
  if (da > db) {
    std::swap(a, b);
    std::swap(da, db);
  }
  if (db <= margin_px) return std::nullopt;
  if (da < margin_px) {
    a = a + (b - a) * ((margin_px - da) / (db - da));
  }
  return std::make_pair(a, b);
}

std::optional<FittedEdge> FitEdge(const CameraIntrinsics& camera,
                                  const std::vector<Eigen::Vector2d>& raw,
                                  const DetectOptions& options) {
  if (static_cast<int>(raw.size()) < options.min_points_per_line) return std::nullopt;
  const std::vector<Eigen::Vector2d> ideal = UndistortPixels(camera, raw);
  FittedEdge out;
  try {
    out.line = FitLineRejectingOutliers(ideal, nullptr, options.outlier_px);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  double sum = 0.0;
  for (std::size_t k = 0; k < ideal.size(); ++k) {
    const double d = SignedDistanceToLine(out.line, ideal[k]);
    if (std::abs(d) <= options.outlier_px) {
      out.inliers.push_back(raw[k]);
      sum += d * d;
    }
  }
  if (static_cast<int>(out.inliers.size()) < options.min_points_per_line) return std::nullopt;
  out.points = ideal.size();
  out.rms_px = std::sqrt(sum / out.inliers.size());
  out.inlier_fraction = static_cast<double>(out.inliers.size()) / ideal.size();
  return out;
}

double BowPx(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& line) {
  const double n = line.head<2>().norm();
  if (points.size() < 3 || !(n > 0.0)) return 0.0;
  const Eigen::Vector2d normal = line.head<2>() / n;
  const Eigen::Vector2d along(-normal.y(), normal.x());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, mean = 0.0;
  for (const Eigen::Vector2d& p : points) mean += p.dot(along) / points.size();
  Eigen::MatrixXd a(points.size(), 3);
  Eigen::VectorXd b(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double u = points[k].dot(along) - mean;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    a.row(k) << 1.0, u, u * u;
    b(k) = SignedDistanceToLine(line, points[k]);
  }
  const Eigen::Vector3d c = a.colPivHouseholderQr().solve(b);
  const double half = 0.5 * (hi - lo);
  return std::abs(c(2)) * half * half;
}

std::optional<std::string> NotStraight(const FittedEdge& edge, const std::string& name,
                                       const DetectOptions& options) {
  if (edge.rms_px <= options.max_line_rms_px && edge.inlier_fraction >= kMinInlierFraction)
    return std::nullopt;
  char text[160];
  std::snprintf(text, sizeof text,
                "line %s is not straight: %.0f%% of its %zu points within %.1f px of one line, "
                "RMS %.2f px",
                name.c_str(), 100.0 * edge.inlier_fraction, edge.points, options.outlier_px,
                edge.rms_px);
  return std::string(text);
}

}  // namespace groundcal::internal
