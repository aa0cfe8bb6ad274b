// The closed form under pixel noise, against the Cramer-Rao bound of geometry.md's worked
// example (sigma = 0.5 px).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "groundcal/closed_form.h"
#include "groundcal/metrics.h"
#include "test_util.h"

namespace groundcal {
namespace {

constexpr double kSigma = 0.5;
constexpr int kTrials = 300;

// 20 points per line at X = 2..20 m, those inside the 640x480 image (geometry.md).
std::vector<double> WorkedExampleDistances() {
  std::vector<double> d;
  for (int k = 0; k < 20; ++k) d.push_back(2.0 + 18.0 * k / 19.0);
  return d;
}

LineSetView WorkedExampleView(double sigma, std::mt19937_64* rng) {
  return testing::SyntheticView(testing::WorkedExampleK(), 640, 480, testing::WorkedExamplePose(),
                                "lanes", 0.0, {-1.22, 0.0, 1.22}, WorkedExampleDistances(), sigma,
                                rng);
}

Eigen::Matrix<double, 5, 1> StdDevOfBound() {
  std::mt19937_64 rng(0);
  const Eigen::Matrix<double, 5, 5> crlb =
      CramerRaoBound(testing::WorkedExampleK(), testing::WorkedExamplePose(),
                     {WorkedExampleView(0.0, &rng)}, kSigma);
  return crlb.diagonal().cwiseSqrt();
}

TEST(CramerRao, MatchesTheWorkedExample) {
  // geometry.md: sqrt(CRLB) ~ yaw 0.022 deg, pitch 0.017 deg, roll 0.072 deg, h 1.9 mm, b 2.5 mm
  // (given to two digits, hence 5 %).
  const Eigen::Matrix<double, 5, 1> s = StdDevOfBound();
  std::cout << "sqrt(CRLB): yaw " << s[0] << " deg, pitch " << s[1] << " deg, roll " << s[2]
            << " deg, height " << s[3] << " m, lateral " << s[4] << " m\n";
  EXPECT_NEAR(s[0], 0.022, 0.022 * 0.05);
  EXPECT_NEAR(s[1], 0.017, 0.017 * 0.05);
  EXPECT_NEAR(s[2], 0.072, 0.072 * 0.05);
  EXPECT_NEAR(s[3], 0.0019, 0.0019 * 0.05);
  EXPECT_NEAR(s[4], 0.0025, 0.0025 * 0.05);
}

TEST(ClosedFormNoise, WithinTwiceTheBound) {
  const Eigen::Matrix<double, 5, 1> bound = StdDevOfBound();
  std::mt19937_64 rng(2026);
  const GroundPose truth = testing::WorkedExamplePose();
  Eigen::Matrix<double, 5, 1> sum_sq = Eigen::Matrix<double, 5, 1>::Zero();
  for (int t = 0; t < kTrials; ++t) {
    const LineSetView view = WorkedExampleView(kSigma, &rng);
    ASSERT_EQ(view.points.size(), 3u);
    const ClosedFormSolution s = SolveLineSet(testing::WorkedExampleK(), view, 0.0, std::nullopt);
    const PoseError e = PoseDifference(s.Pose(), truth);
    Eigen::Matrix<double, 5, 1> v;
    v << e.yaw, e.pitch, e.roll, e.height, e.lateral;
    sum_sq += v.cwiseProduct(v);
  }
  const Eigen::Matrix<double, 5, 1> rmse = (sum_sq / kTrials).cwiseSqrt();
  const char* names[] = {"yaw", "pitch", "roll", "height", "lateral"};
  for (int i = 0; i < 5; ++i) {
    std::cout << names[i] << ": closed-form RMSE " << rmse[i] << ", sqrt(CRLB) " << bound[i]
              << ", efficiency " << rmse[i] / bound[i] << '\n';
    EXPECT_LT(rmse[i], 2.0 * bound[i]) << names[i];
  }
}

}  // namespace
}  // namespace groundcal
