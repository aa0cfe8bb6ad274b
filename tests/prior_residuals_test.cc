// The priors of problems/prior_residuals.h (OffsetPrior, RandomWalkWeights,
// PoseTemporalResidual, BodyTemporalResidual, MotionPrior): a nominal value worked out by hand,
// the whitening, and a ceres::GradientChecker probe (gradient_probe.h).
#include "prior_residuals.h"

#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <vector>

#include "gradient_probe.h"
#include "groundcal/pose.h"
#include "residual_blocks.h"
#include "test_util.h"

namespace groundcal::problems {
namespace {

using groundcal::testing::MatrixNear;

// =============================================================================================
// OffsetPrior
// =============================================================================================

TEST(OffsetPrior, NominalWhiteningAndJacobian) {
  const CostPtr cost(OffsetPrior::Create(0.01));
  ExpectShape(*cost, 1, {1});
  const double zero = 0.0, off = 0.05;
  EXPECT_EQ(Evaluate1(*cost, {&zero}), 0.0);
  EXPECT_NEAR(Evaluate1(*cost, {&off}), 5.0, 1e-12);  // 0.05 / 0.01
  const CostPtr one(OffsetPrior::Create(1.0));
  const CostPtr half(OffsetPrior::Create(0.5));
  EXPECT_DOUBLE_EQ(Evaluate1(*half, {&off}), 2.0 * Evaluate1(*one, {&off}));
  // Linear: d/dshift = 1/sigma, exactly.
  const Evaluation e = EvaluateWithJacobians(*cost, {&off});
  ASSERT_TRUE(e.returned);
  EXPECT_EQ(e.jacobians[0][0], 100.0);
  const double some = -0.3;
  EXPECT_TRUE(GradientsMatch(*cost, {&some}, {nullptr}));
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

// The turn from R0 to R1 in the camera's axes of frame 0 as (yaw, pitch, roll) = (about -y, x, z),
// computed apart from the residual (Eigen's angle-axis of R0^T R1).
Eigen::Vector3d CameraTurn(const GroundPose& a, const GroundPose& b) {
  const Eigen::AngleAxisd turn(GroundFromCamera::FromPose(a).rotation.transpose() *
                               GroundFromCamera::FromPose(b).rotation);
  const Eigen::Vector3d v = turn.angle() * turn.axis();
  return Eigen::Vector3d(-v.y(), v.x(), v.z());
}

TEST(PoseTemporalResidual, Nominal) {
  const std::array<double, 5> weights = {1, 2, 3, 4, 5};
  const CostPtr cost(PoseTemporalResidual::Create(weights));
  ExpectShape(*cost, 5, {4, 3, 4, 3});
  // Yaw +0.2 deg, pitch -0.1 deg, roll +0.3 deg, height +0.01 m, lateral -0.02 m: the turn along
  // the camera's axes, height and lateral each times its weight; the centres' X (5 and -3 m)
  // does not enter.
  const GroundPose p0 = PoseWith(1.0, -10.0, 0.5, 0.6, 0.3);
  const GroundPose p1 = PoseWith(1.2, -10.1, 0.8, 0.61, 0.28);
  const PerFrameBlocks b0 = PerFrame(p0, 5.0);
  const PerFrameBlocks b1 = PerFrame(p1, -3.0);
  const std::vector<double> r = Evaluate(
      *cost, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()});
  const Eigen::Vector3d turn = CameraTurn(p0, p1);
  const Eigen::Matrix<double, 5, 1> expected =
      (Eigen::Matrix<double, 5, 1>() << turn[0], 2 * turn[1], 3 * turn[2], 4 * 0.01, 5 * -0.02)
          .finished();
  // The quaternion round trip costs ~1e-16 rad; the height and lateral differences carry the
  // rounding of 0.61 - 0.6.
  EXPECT_TRUE(MatrixNear(Eigen::Map<const Eigen::Matrix<double, 5, 1>>(r.data()), expected, 1e-12));
  // The camera is pitched by 10 deg: a turn about G's Z (yaw) is cos(10 deg) about its up axis
  // and -sin(10 deg) about its optical axis (roll); the angles' differences hold to that.
  const double c = std::cos(10.0 * kDegToRad), s = std::sin(10.0 * kDegToRad);
  EXPECT_NEAR(turn[0], c * 0.2 * kDegToRad, 0.003 * kDegToRad);
  EXPECT_NEAR(turn[1], -0.1 * kDegToRad, 0.003 * kDegToRad);
  EXPECT_NEAR(turn[2], (0.3 - s * 0.2) * kDegToRad, 0.003 * kDegToRad);
  // For a level camera the turn is the angles' differences to first order (the products of the
  // 0.1-0.3 deg changes, ~1e-5 rad, remain).
  const Eigen::Vector3d level =
      CameraTurn(PoseWith(1.0, 0.0, 0.0, 0.6, 0.3), PoseWith(1.2, -0.1, 0.3, 0.6, 0.3));
  EXPECT_TRUE(MatrixNear(level, Eigen::Vector3d(0.2, -0.1, 0.3) * kDegToRad, 2e-5));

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
  const GroundPose p0 = PoseWith(179.0, -10.0, 0.5, 0.6, 0.3);
  const GroundPose p1 = PoseWith(-179.0, -10.0, 0.5, 0.6, 0.3);
  const PerFrameBlocks b0 = PerFrame(p0);
  const PerFrameBlocks b1 = PerFrame(p1);
  const std::vector<double> forward = Evaluate(
      *cost, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()});
  const std::vector<double> back = Evaluate(
      *cost, {b1.quaternion.data(), b1.centre.data(), b0.quaternion.data(), b0.centre.data()});
  // A turn of 2 deg about G's Z, seen along the axes of a camera pitched by 10 deg.
  const Eigen::Vector3d turn = CameraTurn(p0, p1);
  EXPECT_NEAR(turn.norm(), 2.0 * kDegToRad, 1e-12);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(forward[i], turn[i], 1e-12);
    EXPECT_NEAR(back[i], -turn[i], 1e-6 * kDegToRad);  // the same turn back, in frame 1's axes
  }
  EXPECT_NEAR(forward[0], 2.0 * kDegToRad * std::cos(10.0 * kDegToRad), 1e-3 * kDegToRad);
  for (int i = 3; i < 5; ++i) {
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

// A camera looking straight down, turned about its own axes by (pitch_deg, 0, roll_deg) away
// from R_down (yaw 30 deg, pitch -90, roll 0): the blocks of a pose near or through the pole.
PerFrameBlocks NearStraightDown(double pitch_deg, double roll_deg) {
  const GroundFromCamera down = GroundFromCamera::FromPose(PoseWith(30.0, -90.0, 0.0, 2.0, 0.1));
  // The camera's x axis (right) is the pitch axis, its z axis (optical) the roll axis.
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(pitch_deg * kDegToRad, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(roll_deg * kDegToRad, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  const Eigen::Quaterniond q(down.rotation * turn);
  return {{q.w(), q.x(), q.y(), q.z()},
          {down.translation.x(), down.translation.y(), down.translation.z()}};
}

TEST(PoseTemporalResidual, SmoothThroughStraightDown) {
  // Euler angles are singular at pitch -90: a pitch of 0.01 deg through the pole flips yaw and
  // roll by 180 deg, and at the pole their derivatives are 0/0. The prior on the logarithm of
  // the relative rotation sees 0.02 deg of pitch, and has finite derivatives everywhere.
  const CostPtr cost(PoseTemporalResidual::Create({1, 1, 1, 1, 1}));
  const PerFrameBlocks before = NearStraightDown(-0.01, 0.0);
  const PerFrameBlocks after = NearStraightDown(0.01, 0.0);
  const std::vector<double> r = Evaluate(*cost, {before.quaternion.data(), before.centre.data(),
                                                 after.quaternion.data(), after.centre.data()});
  EXPECT_NEAR(r[0], 0.0, 1e-12);               // yaw
  EXPECT_NEAR(r[1], 0.02 * kDegToRad, 1e-12);  // pitch: up is positive
  EXPECT_NEAR(r[2], 0.0, 1e-12);               // roll
  EXPECT_NEAR(r[3], 0.0, 1e-15);
  EXPECT_NEAR(r[4], 0.0, 1e-15);
  // A sequence of frames turning through the pole, 0.01 deg a step: every step's residual is
  // that step, not a jump, and its derivatives are finite and right. (Every straight-down
  // rotation has w = z = 0 in its quaternion, where GradientChecker's steps, relative to each
  // component, vanish: central differences on the manifold's tangent instead.)
  const ceres::QuaternionManifold quaternion;
  for (int k = -5; k < 5; ++k) {
    const PerFrameBlocks a = NearStraightDown(0.01 * k, 0.02 * k);
    const PerFrameBlocks b = NearStraightDown(0.01 * (k + 1), 0.02 * (k + 1));
    const Evaluation e = EvaluateWithJacobians(
        *cost, {a.quaternion.data(), a.centre.data(), b.quaternion.data(), b.centre.data()});
    ASSERT_TRUE(e.returned);
    EXPECT_TRUE(e.AllFinite()) << "step " << k;
    const double angle =
        std::sqrt(e.residuals[0] * e.residuals[0] + e.residuals[1] * e.residuals[1] +
                  e.residuals[2] * e.residuals[2]);
    EXPECT_LT(angle, 0.03 * kDegToRad) << "step " << k;
    EXPECT_GT(angle, 0.02 * kDegToRad) << "step " << k;
    for (int block : {0, 2}) {
      const double* q = block == 0 ? a.quaternion.data() : b.quaternion.data();
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus_jacobian;
      quaternion.PlusJacobian(q, plus_jacobian.data());
      const Eigen::Matrix<double, 5, 3> analytic =
          Eigen::Map<const Eigen::Matrix<double, 5, 4, Eigen::RowMajor>>(
              e.jacobians[block].data()) *
          plus_jacobian;
      for (int t = 0; t < 3; ++t) {
        std::array<double, 4> up, down;
        double delta[3] = {0, 0, 0};
        delta[t] = 1e-6;
        quaternion.Plus(q, delta, up.data());
        delta[t] = -1e-6;
        quaternion.Plus(q, delta, down.data());
        const auto at = [&](const std::array<double, 4>& moved) {
          return Evaluate(*cost,
                          {block == 0 ? moved.data() : a.quaternion.data(), a.centre.data(),
                           block == 2 ? moved.data() : b.quaternion.data(), b.centre.data()});
        };
        const std::vector<double> ru = at(up), rd = at(down);
        for (int i = 0; i < 5; ++i) {
          EXPECT_NEAR(analytic(i, t), (ru[i] - rd[i]) / 2e-6, 1e-6)
              << "step " << k << ", block " << block << ", residual " << i << ", tangent " << t;
        }
      }
    }
  }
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
