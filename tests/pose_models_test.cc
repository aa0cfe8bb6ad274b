// The pose models of problems/pose_models.h: how a frame's parameter blocks give the camera's
// pose (PerFramePose, MountPose), and the block index tables of the mount model.
#include "pose_models.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"
#include "residual_blocks.h"
#include "test_util.h"

namespace groundcal::problems {
namespace {

using groundcal::testing::MatrixNear;
using groundcal::testing::WorkedExamplePose;

// =============================================================================================
// Pose models
// =============================================================================================

TEST(PoseModels, PerFrameQuaternionGivesTheWorkedExampleRotation) {
  Eigen::Matrix3d printed;
  printed << 0.0159366257, -0.1737674183, 0.984657762, -0.9998360705, 0.0056947432, 0.0171872652,
      -0.0085939598, -0.9847702546, -0.1736481777;
  const PerFrameBlocks b = PerFrame(WorkedExamplePose());
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  PerFramePose()(b.quaternion.data(), b.centre.data(), &r, &t);
  EXPECT_TRUE(MatrixNear(r, printed, 1e-9));  // printed to 10 decimals
  EXPECT_TRUE(MatrixNear(t, Eigen::Vector3d(0, 0.3, 0.6), 0));
}

TEST(PoseModels, MountWithZeroBodyIsTheMount) {
  MountPose model;
  model.camera_x = 1.5;
  const std::array<double, 5> mount = Mount(WorkedExamplePose());
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  model(mount.data(), kZeroBody.data(), &r, &t);
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose(), 1.5);
  EXPECT_TRUE(MatrixNear(r, g.rotation, 1e-15));
  EXPECT_TRUE(MatrixNear(t, Eigen::Vector3d(1.5, 0.3, 0.6), 0));
}

TEST(PoseModels, BodyMovesTheCameraAboutTheReferencePoint) {
  MountPose model;
  model.camera_x = 2.0;
  const std::array<double, 5> mount = MountBlock(0, 0, 0, 0.6, 0.2);
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  // Heave and lateral translate the camera.
  const std::array<double, 5> shift = Body(0, 0, 0, 0.1, -0.05);
  model(mount.data(), shift.data(), &r, &t);
  EXPECT_TRUE(MatrixNear(r, CameraAxesInGround(), 0));
  EXPECT_TRUE(MatrixNear(t, Eigen::Vector3d(2.0, 0.15, 0.7), 1e-15));
  // Nose up by p about the point under the vehicle: the camera 2 m ahead rises by 2 sin p.
  const double p = 0.05;
  const std::array<double, 5> pitch = Body(0, p, 0, 0, 0);
  model(mount.data(), pitch.data(), &r, &t);
  EXPECT_TRUE(MatrixNear(t,
                         Eigen::Vector3d(2 * std::cos(p) - 0.6 * std::sin(p), 0.2,
                                         2 * std::sin(p) + 0.6 * std::cos(p)),
                         1e-15));
  EXPECT_TRUE(MatrixNear(r, VehicleRotation(0.0, p, 0.0) * CameraAxesInGround(), 1e-15));
}

// Each table is a permutation of the five block slots, so that every parameter has its own slot
// and the body's duplicate of a mount component is named by the same parameter.
TEST(PoseModels, BlockIndexTablesArePermutations) {
  for (const auto index : {MountIndex, BodyIndex}) {
    std::array<int, 5> seen{};
    for (const PoseParameter p : kAllPoseParameters) {
      ASSERT_GE(index(p), 0);
      ASSERT_LT(index(p), 5);
      ++seen[index(p)];
    }
    EXPECT_EQ(seen, (std::array<int, 5>{1, 1, 1, 1, 1}));
  }
  // The helpers put each named number where MountPose reads it: a mount of height 0.6 and
  // lateral 0.2 puts the camera at (x, 0.2, 0.6); body heave 0.1 and lateral -0.05 move it.
  MountPose model;
  model.camera_x = 1.0;
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  const std::array<double, 5> mount = MountBlock(0, 0, 0, /*height=*/0.6, /*lateral=*/0.2);
  const std::array<double, 5> body = Body(0, 0, 0, /*heave=*/0.1, /*lateral=*/-0.05);
  model(mount.data(), body.data(), &r, &t);
  EXPECT_TRUE(MatrixNear(t, Eigen::Vector3d(1.0, 0.15, 0.7), 1e-15));
}

}  // namespace
}  // namespace groundcal::problems
