// The priors of problems/prior_residuals.h (LineSpacingPrior, RandomWalkWeights,
// PoseTemporalResidual, BodyTemporalResidual, MotionPrior): a nominal value worked out by hand,
// the whitening, and a ceres::GradientChecker probe (gradient_probe.h).
#include "prior_residuals.h"

#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <vector>

#include "gradient_probe.h"
#include "groundcal/pose.h"
#include "residual_blocks.h"
#include "test_util.h"

namespace groundcal::problems {
namespace {

using groundcal::testing::MatrixNear;

// =============================================================================================
// LineSpacingPrior
// =============================================================================================

TEST(LineSpacingPrior, NominalWhiteningAndJacobian) {
  const CostPtr cost(LineSpacingPrior::Create(1.22, 0.01));
  ExpectShape(*cost, 1, {1, 1});
  const double prev = -1.22, next = 0.0, next_off = 0.05;
  EXPECT_NEAR(Evaluate1(*cost, {&prev, &next}), 0.0, 1e-15);
  // (0.05 - (-1.22) - 1.22) / 0.01 = 5.
  EXPECT_NEAR(Evaluate1(*cost, {&prev, &next_off}), 5.0, 1e-12);
  const CostPtr one(LineSpacingPrior::Create(1.22, 1.0));
  const CostPtr half(LineSpacingPrior::Create(1.22, 0.5));
  EXPECT_DOUBLE_EQ(Evaluate1(*half, {&prev, &next_off}), 2.0 * Evaluate1(*one, {&prev, &next_off}));
  // Linear: d/dprev = -1/sigma, d/dnext = +1/sigma, exactly.
  const Evaluation e = EvaluateWithJacobians(*cost, {&prev, &next_off});
  ASSERT_TRUE(e.returned);
  EXPECT_EQ(e.jacobians[0][0], -100.0);
  EXPECT_EQ(e.jacobians[1][0], 100.0);
}

TEST(LineSpacingPrior, Gradients) {
  const CostPtr cost(LineSpacingPrior::Create(1.22, 0.01));
  const double prev = -1.1, next = 0.3;
  EXPECT_TRUE(GradientsMatch(*cost, {&prev, &next}, {nullptr, nullptr}));
}

// =============================================================================================
// RandomWalkWeights
// =============================================================================================

TEST(RandomWalkWeights, NominalAndSwitchedOff) {
  // dt = 0.04 s: sqrt(dt) = 0.2, so w = 1 / (0.2 sigma).
  const std::array<double, 5> w = RandomWalkWeights({0.01, 0.02, 0.0, 0.5, -1.0}, 0.04);
  EXPECT_NEAR(w[0], 500.0, 1e-9);
  EXPECT_NEAR(w[1], 250.0, 1e-9);
  EXPECT_EQ(w[2], 0.0);  // sigma 0: not smoothed
  EXPECT_NEAR(w[3], 10.0, 1e-12);
  EXPECT_EQ(w[4], 0.0);  // a negative sigma is treated as "off", too
  // Four times the interval, half the weight.
  const std::array<double, 5> w4 = RandomWalkWeights({0.01, 0.02, 0.0, 0.5, -1.0}, 0.16);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(w4[i], 0.5 * w[i], 1e-12 * w[i]);
}

// =============================================================================================
// PoseTemporalResidual
// =============================================================================================

GroundPose PoseWith(double yaw, double pitch, double roll, double height, double lateral) {
  GroundPose p;
  p.yaw = yaw;
  p.pitch = pitch;
  p.roll = roll;
  p.height = height;
  p.lateral = lateral;
  return p;
}

TEST(PoseTemporalResidual, Nominal) {
  const std::array<double, 5> weights = {1, 2, 3, 4, 5};
  const CostPtr cost(PoseTemporalResidual::Create(weights));
  ExpectShape(*cost, 5, {4, 3, 4, 3});
  // Yaw +0.2 deg, pitch -0.1 deg, roll +0.3 deg, height +0.01 m, lateral -0.02 m, each times its
  // weight; the centres' X (5 and -3 m) does not enter.
  const PerFrameBlocks b0 = PerFrame(PoseWith(1.0, -10.0, 0.5, 0.6, 0.3), 5.0);
  const PerFrameBlocks b1 = PerFrame(PoseWith(1.2, -10.1, 0.8, 0.61, 0.28), -3.0);
  const std::vector<double> r = Evaluate(
      *cost, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()});
  const Eigen::Matrix<double, 5, 1> expected =
      (Eigen::Matrix<double, 5, 1>() << 0.2 * kDegToRad, 2 * -0.1 * kDegToRad, 3 * 0.3 * kDegToRad,
       4 * 0.01, 5 * -0.02)
          .finished();
  // The quaternion round trip and YawPitchRoll cost ~1e-16 rad; the height and lateral
  // differences carry the rounding of 0.61 - 0.6.
  EXPECT_TRUE(MatrixNear(Eigen::Map<const Eigen::Matrix<double, 5, 1>>(r.data()), expected, 1e-12));

  // q and -q are the same rotation.
  PerFrameBlocks flipped = b1;
  for (double& c : flipped.quaternion) c = -c;
  const std::vector<double> r_flipped = Evaluate(
      *cost,
      {b0.quaternion.data(), b0.centre.data(), flipped.quaternion.data(), flipped.centre.data()});
  EXPECT_TRUE(
      MatrixNear(Eigen::Map<const Eigen::Matrix<double, 5, 1>>(r_flipped.data()), expected, 1e-12));

  // A weight of 0 switches its component off.
  const CostPtr off(PoseTemporalResidual::Create({0, 2, 0, 4, 0}));
  const std::vector<double> r_off = Evaluate(
      *off, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()});
  EXPECT_EQ(r_off[0], 0.0);
  EXPECT_EQ(r_off[2], 0.0);
  EXPECT_EQ(r_off[4], 0.0);
  EXPECT_NEAR(r_off[1], expected[1], 1e-12);
  EXPECT_NEAR(r_off[3], expected[3], 1e-12);
}

// Yaw 179 deg then -179 deg is a 2 deg turn, not -358 deg.
TEST(PoseTemporalResidual, YawWrapsAcross180) {
  const CostPtr cost(PoseTemporalResidual::Create({1, 1, 1, 1, 1}));
  const PerFrameBlocks b0 = PerFrame(PoseWith(179.0, -10.0, 0.5, 0.6, 0.3));
  const PerFrameBlocks b1 = PerFrame(PoseWith(-179.0, -10.0, 0.5, 0.6, 0.3));
  const std::vector<double> forward = Evaluate(
      *cost, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()});
  EXPECT_NEAR(forward[0], 2.0 * kDegToRad, 1e-12);
  const std::vector<double> back = Evaluate(
      *cost, {b1.quaternion.data(), b1.centre.data(), b0.quaternion.data(), b0.centre.data()});
  EXPECT_NEAR(back[0], -2.0 * kDegToRad, 1e-12);
  for (int i = 1; i < 5; ++i) {
    EXPECT_NEAR(forward[i], 0.0, 1e-12);
    EXPECT_NEAR(back[i], 0.0, 1e-12);
  }
}

TEST(PoseTemporalResidual, Gradients) {
  const CostPtr cost(PoseTemporalResidual::Create({30, 40, 50, 60, 70}));
  const ceres::QuaternionManifold quaternion;
  const std::vector<const ceres::Manifold*> manifolds = {&quaternion, nullptr, &quaternion,
                                                         nullptr};
  const PerFrameBlocks b0 = PerFrame(ProbePose(), kProbeX);
  const PerFrameBlocks b1 = PerFrame(PoseWith(3.4, -11.5, 2.3, 1.13, -0.37), kProbeX + 0.5);
  EXPECT_TRUE(GradientsMatch(
      *cost, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()},
      manifolds));
  // Across the +-180 deg seam of atan2: each frame's yaw jumps by 2 pi under the checker's steps,
  // the wrapped difference does not, so the residual is smooth there and the derivatives hold.
  const PerFrameBlocks c0 = PerFrame(PoseWith(179.5, -12.0, 2.0, 1.1, -0.4));
  const PerFrameBlocks c1 = PerFrame(PoseWith(-179.6, -11.5, 2.3, 1.13, -0.37));
  EXPECT_TRUE(GradientsMatch(
      *cost, {c0.quaternion.data(), c0.centre.data(), c1.quaternion.data(), c1.centre.data()},
      manifolds));
}

// =============================================================================================
// BodyTemporalResidual
// =============================================================================================

TEST(BodyTemporalResidual, NominalAndGradients) {
  const std::array<double, 5> weights = {10, 20, 30, 40, 50};
  const CostPtr cost(BodyTemporalResidual::Create(weights));
  ExpectShape(*cost, 5, {5, 5});
  const std::array<double, 5> b0 = {0.01, -0.02, 0.03, 0.1, -0.2};
  const std::array<double, 5> b1 = {0.015, -0.01, 0.01, 0.12, -0.25};
  // weights * (b1 - b0) = (10 * 0.005, 20 * 0.01, 30 * -0.02, 40 * 0.02, 50 * -0.05).
  const std::vector<double> r = Evaluate(*cost, {b0.data(), b1.data()});
  const std::vector<double> expected = {0.05, 0.2, -0.6, 0.8, -2.5};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r[i], expected[i], 1e-12) << "component " << i;
  // A weight of 0 switches its component off.
  const CostPtr off(BodyTemporalResidual::Create({10, 0, 30, 0, 50}));
  const std::vector<double> r_off = Evaluate(*off, {b0.data(), b1.data()});
  EXPECT_EQ(r_off[1], 0.0);
  EXPECT_EQ(r_off[3], 0.0);
  EXPECT_NEAR(r_off[2], -0.6, 1e-12);
  // Linear, so exact Jacobians -diag(w), +diag(w); the probe checks them numerically too.
  const Evaluation e = EvaluateWithJacobians(*cost, {b0.data(), b1.data()});
  ASSERT_TRUE(e.returned);
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      EXPECT_EQ(e.jacobians[0][5 * i + j], i == j ? -weights[i] : 0.0);
      EXPECT_EQ(e.jacobians[1][5 * i + j], i == j ? weights[i] : 0.0);
    }
  }
  EXPECT_TRUE(GradientsMatch(*cost, {b0.data(), b1.data()}, {nullptr, nullptr}));
}

// =============================================================================================
// MotionPrior
// =============================================================================================

TEST(MotionPrior, NominalAndGradients) {
  // weights 1 / sigma: pitch, roll 0.01 rad, heave 0.02 m, heading and lateral off.
  const std::array<double, 5> weights =
      Body(/*heading=*/0, /*pitch=*/100, /*roll=*/100, /*heave=*/50, /*lateral=*/0);
  const CostPtr cost(MotionPrior::Create(weights));
  ExpectShape(*cost, 5, {5});
  const std::array<double, 5> body = Body(0.1, 0.01, -0.02, 0.03, -0.2);
  const std::vector<double> r = Evaluate(*cost, {body.data()});
  const std::array<double, 5> expected = Body(0.0, 1.0, -2.0, 1.5, 0.0);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r[i], expected[i], 1e-12) << "component " << i;
  // Zero body, zero residual; half the sigma, twice the residual.
  EXPECT_EQ(Evaluate(*cost, {kZeroBody.data()}), std::vector<double>(5, 0.0));
  const CostPtr doubled(MotionPrior::Create(Body(0, 200, 200, 100, 0)));
  const std::vector<double> r2 = Evaluate(*doubled, {body.data()});
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(r2[i], 2.0 * r[i]);
  EXPECT_TRUE(GradientsMatch(*cost, {body.data()}, {nullptr}));
}

}  // namespace
}  // namespace groundcal::problems
