// The residual of problems/point_residuals.h (GroundPointResidual) for both pose models: values
// worked out by hand, agreement with ProjectGroundPoint, a ceres::GradientChecker probe
// (gradient_probe.h), and a point in the focal plane.
#include "point_residuals.h"

#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <vector>

#include "gradient_probe.h"
#include "groundcal/pose.h"
#include "groundcal/projection.h"
#include "pose_models.h"
#include "residual_blocks.h"
#include "test_util.h"

namespace groundcal::problems {
namespace {

using groundcal::testing::MatrixNear;
using groundcal::testing::WorkedExampleK;
using groundcal::testing::WorkedExamplePose;

// ---- GroundPointResidual ----------------------------------------------------------------------

TEST(GroundPointResidual, Shape) {
  const CostPtr per_frame(
      GroundPointResidual<PerFramePose>::Create({}, Eigen::Vector2d(5, 0.5), kProbePixel, 1));
  ExpectShape(*per_frame, 2, {4, 3, 4});
  const CostPtr mount(
      GroundPointResidual<MountPose>::Create({}, Eigen::Vector2d(5, 0.5), kProbePixel, 1));
  ExpectShape(*mount, 2, {5, 5, 4});
}

// By hand: a level camera (yaw, pitch, roll 0) at height 1.3 m over the origin sees the ground
// point (X, Y) = (5, 0.5) at camera coordinates (-Y, h, X) = (-0.5, 1.3, 5), so at the pixel
// (330 - 500 * 0.5 / 5, 250 + 470 * 1.3 / 5) = (280, 372.2) with intrinsics (500, 470, 330, 250).
// Observed at (283, 370) with sigma 0.5, the residual is ((280 - 283), (372.2 - 370)) / 0.5.
TEST(GroundPointResidual, LevelCameraMatchesHandValues) {
  const double intrinsics[4] = {500.0, 470.0, 330.0, 250.0};
  GroundPose level;
  level.height = 1.3;
  const Eigen::Vector2d ground(5.0, 0.5), observed(283.0, 370.0);
  const Eigen::Vector2d expected((280.0 - 283.0) / 0.5, (372.2 - 370.0) / 0.5);
  const PerFrameBlocks b = PerFrame(level);
  const CostPtr per_frame(GroundPointResidual<PerFramePose>::Create({}, ground, observed, 0.5));
  const std::vector<double> r =
      Evaluate(*per_frame, {b.quaternion.data(), b.centre.data(), intrinsics});
  EXPECT_TRUE(MatrixNear(Eigen::Vector2d(r[0], r[1]), expected, kHandTol));
  // The mount model with the body at rest is the same camera.
  const std::array<double, 5> mount = Mount(level);
  const CostPtr on_mount(GroundPointResidual<MountPose>::Create({}, ground, observed, 0.5));
  const std::vector<double> m = Evaluate(*on_mount, {mount.data(), kZeroBody.data(), intrinsics});
  EXPECT_TRUE(MatrixNear(Eigen::Vector2d(m[0], m[1]), expected, kHandTol));
  // Moving the camera 1 m forward brings the point to 4 m: (330 - 62.5, 250 + 152.75).
  PerFrameBlocks ahead = b;
  ahead.centre[0] = 1.0;
  const std::vector<double> a =
      Evaluate(*per_frame, {ahead.quaternion.data(), ahead.centre.data(), intrinsics});
  EXPECT_TRUE(MatrixNear(Eigen::Vector2d(a[0], a[1]),
                         Eigen::Vector2d((267.5 - 283.0) / 0.5, (402.75 - 370.0) / 0.5), kHandTol));
}

// Zero at the projection of the worked example's pose (ProjectGroundPoint), for points near and
// far, left and right.
TEST(GroundPointResidual, PerFrameAgreesWithProjectGroundPoint) {
  const GroundPose pose = WorkedExamplePose();
  const PerFrameBlocks b = PerFrame(pose, 0.4);
  const GroundFromCamera g = GroundFromCamera::FromPose(pose, 0.4);
  for (const Eigen::Vector2d& ground : {Eigen::Vector2d(3, -1.22), Eigen::Vector2d(6, 0.61),
                                        Eigen::Vector2d(20, 1.22), Eigen::Vector2d(2.5, 0)}) {
    const auto pixel = ProjectGroundPoint(WorkedExampleK(), g, ground);
    ASSERT_TRUE(pixel.has_value());
    const CostPtr cost(GroundPointResidual<PerFramePose>::Create({}, ground, *pixel, 0.3));
    const std::vector<double> r =
        Evaluate(*cost, {b.quaternion.data(), b.centre.data(), kWorkedIntrinsics});
    EXPECT_TRUE(MatrixNear(Eigen::Vector2d(r[0], r[1]), Eigen::Vector2d::Zero(), kHandTol))
        << ground.transpose();
  }
}

TEST(GroundPointResidual, PerFrameGradients) {
  const PerFrameBlocks b = PerFrame(ProbePose(), kProbeX);
  const CostPtr cost(GroundPointResidual<PerFramePose>::Create({}, Eigen::Vector2d(6.0, 0.8),
                                                               kProbePixel, kProbeSigma));
  const ceres::QuaternionManifold quaternion;
  EXPECT_TRUE(GradientsMatch(*cost, {b.quaternion.data(), b.centre.data(), kProbeIntrinsics},
                             {&quaternion, nullptr, nullptr}));
}

TEST(GroundPointResidual, MountGradients) {
  MountPose model;
  model.camera_x = kProbeCameraX;
  const CostPtr cost(GroundPointResidual<MountPose>::Create(model, Eigen::Vector2d(6.0, 0.8),
                                                            kProbePixel, kProbeSigma));
  EXPECT_TRUE(GradientsMatch(*cost, {kProbeMount.data(), kProbeBody.data(), kProbeIntrinsics},
                             {nullptr, nullptr, nullptr}));
}

// A point in the camera's focal plane: finite residuals and Jacobians (the 1e-9 depth floor).
TEST(GroundPointResidual, PointInTheFocalPlaneIsFinite) {
  GroundPose level;
  level.height = 1.3;
  const PerFrameBlocks b = PerFrame(level);
  const CostPtr cost(
      GroundPointResidual<PerFramePose>::Create({}, Eigen::Vector2d(0.0, 0.5), kProbePixel, 1.0));
  const Evaluation e =
      EvaluateWithJacobians(*cost, {b.quaternion.data(), b.centre.data(), kProbeIntrinsics});
  EXPECT_TRUE(e.returned);
  for (double v : e.residuals) EXPECT_TRUE(std::isfinite(v));
  for (const auto& j : e.jacobians) {
    for (double v : j) EXPECT_TRUE(std::isfinite(v));
  }
}

}  // namespace
}  // namespace groundcal::problems
