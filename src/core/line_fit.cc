#include "groundcal/line_fit.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "groundcal/error.h"
#include "groundcal/projection.h"
#include "groundcal/random.h"

namespace groundcal {
namespace {

// FitLineRejectingOutliers scores at most this many candidate lines: all of them when there are
// no more (lines of up to 64 points, or 2048 with an anchor: the tens of points of a detected
// line), else minimal sets drawn from a seeded stream until, with the best line's fraction w of
// supporting points, a draw free of outliers has been missed with probability below
// kMissProbability ((1 - w^2)^draws for pairs, RANSAC's adaptive count: 62 draws for w = 0.6),
// and at most this many (2048 draws miss for a fraction of 0.1 with probability 1e-9). Each
// candidate costs one pass over the points, so the fit is linear in them (it was cubic: every
// pair, 55 s for one line of 3 000 points).
constexpr size_t kMaxCandidates = 2048;
constexpr double kMissProbability = 1e-12;

// Draws needed so that every one of them misses an all-inlier minimal set of `size` points
// with probability below kMissProbability, for a fraction `w` of inliers.
double DrawsNeeded(double w, int size) {
  const double all_in = std::pow(w, size);
  if (!(all_in < 1.0)) return 0.0;
  if (!(all_in > 0.0)) return static_cast<double>(kMaxCandidates);
  return std::log(kMissProbability) / std::log1p(-all_in);
}

// Direction of largest spread of points about a centre: the eigenvector of the scatter matrix
// with the larger eigenvalue. Returns false when the points do not spread at all.
bool PrincipalDirection(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& centre,
                        Eigen::Vector2d* direction) {
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  double scale = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector2d d = p - centre;
    scatter += d * d.transpose();
    scale = std::max(scale, d.cwiseAbs().maxCoeff());
  }
  // Points that coincide to ~1e-9 of their distance from the image origin are one point.
  const double tiny = 1e-9 * std::max(1.0, centre.cwiseAbs().maxCoeff());
  if (scale <= tiny) return false;
  // The major axis of a 2x2 scatter matrix, in closed form.
  const double angle = 0.5 * std::atan2(2.0 * scatter(0, 1), scatter(0, 0) - scatter(1, 1));
  *direction = Eigen::Vector2d(std::cos(angle), std::sin(angle));
  return true;
}

}  // namespace

Eigen::Vector3d FitLine(const std::vector<Eigen::Vector2d>& points) {
  if (points.size() < 2) {
    throw DegenerateError("a line needs at least two points, it has " +
                          std::to_string(points.size()));
  }
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& p : points) centre += p;
  centre /= static_cast<double>(points.size());
  Eigen::Vector2d direction;
  if (!PrincipalDirection(points, centre, &direction)) {
    throw DegenerateError("all points of a line coincide");
  }
  const Eigen::Vector2d normal(-direction.y(), direction.x());
  return NormalizeLine(Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(centre)));
}

Eigen::Vector3d FitLineThroughPoint(const std::vector<Eigen::Vector2d>& points,
                                    const Eigen::Vector2d& anchor) {
  if (points.empty()) throw DegenerateError("a line needs at least one point");
  Eigen::Vector2d direction;
  if (!PrincipalDirection(points, anchor, &direction)) {
    throw DegenerateError("the points of a line coincide with the vanishing point");
  }
  const Eigen::Vector2d normal(-direction.y(), direction.x());
  return NormalizeLine(Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(anchor)));
}

Eigen::Vector3d FitLineRejectingOutliers(const std::vector<Eigen::Vector2d>& points,
                                         const Eigen::Vector2d* anchor, double threshold,
                                         int* kept) {
  const auto fit = [&](const std::vector<Eigen::Vector2d>& p) {
    return anchor != nullptr ? FitLineThroughPoint(p, *anchor) : FitLine(p);
  };
  const auto within = [&](const Eigen::Vector3d& line) {
    std::vector<Eigen::Vector2d> in;
    for (const auto& p : points) {
      if (std::abs(SignedDistanceToLine(line, p)) <= threshold) in.push_back(p);
    }
    return in;
  };
  const size_t minimal = anchor != nullptr ? 1 : 2;
  if (points.size() <= minimal + 1) {
    if (kept != nullptr) *kept = static_cast<int>(points.size());
    return fit(points);
  }
  // Consensus over the minimal lines (every one, or kMaxCandidates drawn).
  const int n = static_cast<int>(points.size());
  int best_count = 0;
  double best_sum = 0.0;
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  const auto consider = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    if ((a - b).norm() < 1e-9) return;
    const Eigen::Vector3d line = NormalizeLine(a.homogeneous().cross(b.homogeneous()));
    int count = 0;
    double sum = 0.0;
    for (int k = 0; k < n; ++k) {
      // A line that cannot reach the best count any more cannot win, nor tie.
      if (count + (n - k) < best_count) return;
      const double d = std::abs(SignedDistanceToLine(line, points[k]));
      if (d <= threshold) {
        ++count;
        sum += d;
      }
    }
    if (count > best_count || (count == best_count && sum < best_sum)) {
      best_count = count;
      best_sum = sum;
      best = line;
    }
  };
  const size_t all = anchor != nullptr ? points.size() : points.size() * (points.size() - 1) / 2;
  if (all <= kMaxCandidates) {
    for (size_t i = 0; i < points.size(); ++i) {
      if (anchor != nullptr) {
        consider(*anchor, points[i]);
        continue;
      }
      for (size_t j = i + 1; j < points.size(); ++j) consider(points[i], points[j]);
    }
  } else {
    // Seeded by the number of points alone: the same points give the same line.
    std::mt19937_64 rng(DeriveSeed(0x6c696e65u, points.size()));
    const auto draw = [&](size_t below) {
      return std::min(static_cast<size_t>(Uniform(rng) * below), below - 1);
    };
    const int size = anchor != nullptr ? 1 : 2;
    for (size_t c = 0; c < kMaxCandidates; ++c) {
      if (c >= DrawsNeeded(static_cast<double>(best_count) / n, size)) break;
      const size_t i = draw(points.size());
      if (anchor != nullptr) {
        consider(*anchor, points[i]);
        continue;
      }
      size_t j = draw(points.size() - 1);
      if (j >= i) ++j;
      consider(points[i], points[j]);
    }
  }
  std::vector<Eigen::Vector2d> inliers =
      best_count >= static_cast<int>(minimal) ? within(best) : points;
  Eigen::Vector3d line = fit(inliers);
  for (int round = 0; round < 2; ++round) {
    std::vector<Eigen::Vector2d> next = within(line);
    if (next.size() < minimal || next.size() == inliers.size()) break;
    inliers = std::move(next);
    line = fit(inliers);
  }
  if (kept != nullptr) *kept = static_cast<int>(inliers.size());
  return line;
}

}  // namespace groundcal
