// The robust line fit (FitLineRejectingOutliers): it finds the line of the inliers among gross
// outliers, with or without an anchor, deterministically, and in time linear in the points (it
// tried every pair: one line of 3 000 points took 55 s).
#include "groundcal/line_fit.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "groundcal/projection.h"

namespace groundcal {
namespace {

// The true line j = 0.2 i + 100 (normalised) and `n` points on it for i in [0, 640), with
// `sigma` px of noise across it; a fraction `outliers` of them moved 20-80 px off it.
struct NoisyLine {
  Eigen::Vector3d truth;
  std::vector<Eigen::Vector2d> points;
  int inliers = 0;
};

NoisyLine MakeLine(int n, double sigma, double outliers, uint64_t seed) {
  NoisyLine line;
  line.truth = NormalizeLine(Eigen::Vector3d(0.2, -1.0, 100.0));
  const Eigen::Vector2d normal = line.truth.head<2>();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, sigma);
  for (int k = 0; k < n; ++k) {
    const double i = 640.0 * unit(rng);
    Eigen::Vector2d p(i, 0.2 * i + 100.0);
    if (unit(rng) < outliers) {
      p += (unit(rng) < 0.5 ? -1.0 : 1.0) * (20.0 + 60.0 * unit(rng)) * normal;
    } else {
      p += noise(rng) * normal;
      ++line.inliers;
    }
    line.points.push_back(p);
  }
  return line;
}

// Largest distance (px) between two lines over the image's columns 0..640.
double LineGap(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const auto row = [](const Eigen::Vector3d& l, double i) { return -(l.x() * i + l.z()) / l.y(); };
  return std::max(std::abs(row(a, 0.0) - row(b, 0.0)), std::abs(row(a, 640.0) - row(b, 640.0)));
}

double Seconds(const std::chrono::steady_clock::time_point& start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST(FitLineRejectingOutliers, ShortLineKeepsItsInliers) {
  const NoisyLine line = MakeLine(20, 0.3, 0.2, 1);
  int kept = 0;
  const Eigen::Vector3d fit = FitLineRejectingOutliers(line.points, nullptr, 2.0, &kept);
  EXPECT_EQ(kept, line.inliers);
  EXPECT_LT(LineGap(fit, line.truth), 0.5);
  // Plain TLS is dragged off by the outliers.
  EXPECT_GT(LineGap(FitLine(line.points), line.truth), 2.0);
}

TEST(FitLineRejectingOutliers, LongLineIsLinearInThePoints) {
  // 3 000 points, 30 % outliers: under a second (was 55 s), on the inliers' line.
  const NoisyLine line = MakeLine(3000, 0.5, 0.3, 2);
  const auto start = std::chrono::steady_clock::now();
  int kept = 0;
  const Eigen::Vector3d fit = FitLineRejectingOutliers(line.points, nullptr, 2.0, &kept);
  const double seconds = Seconds(start);
  std::cout << "3000 points: " << seconds << " s, kept " << kept << " of " << line.inliers
            << " inliers\n";
  EXPECT_LT(seconds, 3.0);
  EXPECT_LT(LineGap(fit, line.truth), 0.1);
  // Every inlier within 2 px (4 sigma) is kept, no outlier (they are 20 px away at least).
  EXPECT_LE(kept, line.inliers);
  EXPECT_GE(kept, line.inliers - 3);
  // Deterministic.
  EXPECT_EQ(FitLineRejectingOutliers(line.points, nullptr, 2.0), fit);
}

TEST(FitLineRejectingOutliers, HundredThousandPointsWithAnAnchor) {
  // Through a vanishing point on the line (the anchor): 10^5 points, 40 % outliers (it tried
  // every point, quadratic).
  const NoisyLine line = MakeLine(100000, 0.5, 0.4, 3);
  const Eigen::Vector2d anchor(1000.0, 300.0);  // on j = 0.2 i + 100
  auto start = std::chrono::steady_clock::now();
  int kept = 0;
  const Eigen::Vector3d fit = FitLineRejectingOutliers(line.points, &anchor, 2.0, &kept);
  const double anchored = Seconds(start);
  EXPECT_LT(LineGap(fit, line.truth), 0.05);
  EXPECT_NEAR(SignedDistanceToLine(fit, anchor), 0.0, 1e-9);
  EXPECT_GE(kept, line.inliers - 20);
  EXPECT_LE(kept, line.inliers);
  // And without it.
  start = std::chrono::steady_clock::now();
  const Eigen::Vector3d free = FitLineRejectingOutliers(line.points, nullptr, 2.0);
  const double unanchored = Seconds(start);
  std::cout << "100000 points: " << anchored << " s with the anchor, " << unanchored
            << " s without\n";
  EXPECT_LT(LineGap(free, line.truth), 0.05);
  EXPECT_LT(anchored, 5.0);
  EXPECT_LT(unanchored, 5.0);
}

}  // namespace
}  // namespace groundcal
