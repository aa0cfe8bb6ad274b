// VarianceOfMean (problems/drive_variance.h): the variance of a series' mean from its own
// autocovariance, against series whose answer is known.
#include "drive_variance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace groundcal::problems {
namespace {

// An AR(1) series x_t = rho x_(t-1) + e_t, e_t ~ N(0, 1), started in its stationary state.
std::vector<double> Ar1(double rho, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<double> x(n);
  x[0] = normal(rng) / std::sqrt(1.0 - rho * rho);
  for (int t = 1; t < n; ++t) x[t] = rho * x[t - 1] + normal(rng);
  return x;
}

// The variance of the mean of n samples of that AR(1), exactly:
// (1/n^2) sum_(s,t) rho^|s-t| / (1 - rho^2).
double Ar1VarianceOfMean(double rho, int n) {
  double sum = n;
  for (int lag = 1; lag < n; ++lag) sum += 2.0 * (n - lag) * std::pow(rho, lag);
  return sum / (1.0 - rho * rho) / (static_cast<double>(n) * n);
}

// Independent samples: the sample variance / n.
TEST(VarianceOfMean, IndependentSamplesGiveTheSampleVarianceOverN) {
  const std::vector<double> x = Ar1(0.0, 4000, 1);
  double mean = 0.0, square = 0.0;
  for (double v : x) mean += v / x.size();
  for (double v : x) square += (v - mean) * (v - mean) / x.size();
  const double v = VarianceOfMean(x);
  EXPECT_NEAR(v / (square / x.size()), 1.0, 0.1);
  EXPECT_NEAR(v / Ar1VarianceOfMean(0.0, 4000), 1.0, 0.15);
}

// A slowly wandering series: the mean's variance is (1 + rho) / (1 - rho) = 19 times that of
// independent samples of the same variance at rho = 0.9, and the estimate finds most of it
// (averaged over 20 series of 3000 samples), where sample variance / n would be 19 times too
// small. Like every kernel estimator it falls short on a series that stays correlated over a
// large part of its length: at rho = 0.98 (a correlation time of 50 samples) it gives ~2/3.
TEST(VarianceOfMean, CorrelatedSamples) {
  struct Case {
    double rho, low, high;
  };
  for (const Case c : {Case{0.5, 0.85, 1.1}, Case{0.9, 0.8, 1.05}, Case{0.98, 0.55, 0.85}}) {
    SCOPED_TRACE(::testing::Message() << "rho " << c.rho);
    const int n = 3000;
    double ratio = 0.0;
    for (unsigned seed = 1; seed <= 20; ++seed) {
      ratio += VarianceOfMean(Ar1(c.rho, n, seed)) / Ar1VarianceOfMean(c.rho, n) / 20.0;
    }
    EXPECT_GT(ratio, c.low);
    EXPECT_LT(ratio, c.high);
  }
}

// A 300-frame drive whose body motion has a correlation time of 10 frames (rho = 0.9): over 400
// drives the z-score of the mean is ~1.5 in root mean square with the estimate (the short
// series' shortfall above), against ~4.4 with sample variance / n.
TEST(VarianceOfMean, ZScoresOfTheMean) {
  const int n = 300, drives = 400;
  double z2 = 0.0, z2_independent = 0.0;
  for (unsigned seed = 1; seed <= drives; ++seed) {
    const std::vector<double> x = Ar1(0.9, n, seed + 1000);
    double mean = 0.0, square = 0.0;
    for (double v : x) mean += v / n;
    for (double v : x) square += (v - mean) * (v - mean) / (n - 1);
    z2 += mean * mean / VarianceOfMean(x) / drives;
    z2_independent += mean * mean / (square / n) / drives;
  }
  EXPECT_GT(std::sqrt(z2), 1.0);
  EXPECT_LT(std::sqrt(z2), 1.7);
  EXPECT_GT(std::sqrt(z2_independent), 3.5);
}

TEST(VarianceOfMean, ConstantAndShortSeries) {
  EXPECT_EQ(VarianceOfMean(std::vector<double>(50, 1.25)), 0.0);
  EXPECT_EQ(VarianceOfMean({}), 0.0);
  EXPECT_EQ(VarianceOfMean({3.0}), 0.0);
  EXPECT_GT(VarianceOfMean({1.0, 2.0}), 0.0);
  EXPECT_GE(VarianceOfMean({1.0, -1.0, 1.0, -1.0, 1.0, -1.0}), 0.0);
}

}  // namespace
}  // namespace groundcal::problems
