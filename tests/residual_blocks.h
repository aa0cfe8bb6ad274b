// Test helpers for the residuals of problems/: the parameter blocks of the two pose models made
// from a pose or from named numbers (so that no test writes a block's layout by hand), and a
// general point for the gradient probes. Shared by the *_residuals_test.cc and
// pose_models_test.cc.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"
#include "pose_models.h"

namespace groundcal::problems {

// For values worked out in closed form in double precision: the functors and the hand formulae
// differ only by rounding, ~1e-13 relative on values of O(100) px.
inline constexpr double kHandTol = 1e-9;

// The worked example's intrinsics (worked-example.md): fx, fy, cx, cy.
inline const double kWorkedIntrinsics[4] = {480.0, 480.0, 320.0, 240.0};

// ---- parameter blocks ------------------------------------------------------------------------

// PerFramePose's blocks: the quaternion (w, x, y, z) of R_gc and the optical centre in G.
struct PerFrameBlocks {
  std::array<double, 4> quaternion;
  std::array<double, 3> centre;
};

inline PerFrameBlocks PerFrame(const GroundPose& pose, double x = 0.0) {
  const GroundFromCamera g = GroundFromCamera::FromPose(pose, x);
  const Eigen::Quaterniond q(g.rotation);
  return {{q.w(), q.x(), q.y(), q.z()}, {g.translation.x(), g.translation.y(), g.translation.z()}};
}

// MountPose's mount block of yaw, pitch, roll (radians), height and lateral (m).
inline std::array<double, 5> MountBlock(double yaw, double pitch, double roll, double height,
                                        double lateral) {
  std::array<double, 5> m{};
  m[MountIndex(PoseParameter::kYaw)] = yaw;
  m[MountIndex(PoseParameter::kPitch)] = pitch;
  m[MountIndex(PoseParameter::kRoll)] = roll;
  m[MountIndex(PoseParameter::kHeight)] = height;
  m[MountIndex(PoseParameter::kLateral)] = lateral;
  return m;
}

// The mount block of a pose (degrees to radians).
inline std::array<double, 5> Mount(const GroundPose& pose) {
  return MountBlock(pose.yaw * kDegToRad, pose.pitch * kDegToRad, pose.roll * kDegToRad,
                    pose.height, pose.lateral);
}

// A body block of heading, pitch, roll (radians), heave and lateral (m): each component names
// the mount component it duplicates.
inline std::array<double, 5> Body(double heading, double pitch, double roll, double heave,
                                  double lateral) {
  std::array<double, 5> b{};
  b[BodyIndex(PoseParameter::kYaw)] = heading;
  b[BodyIndex(PoseParameter::kPitch)] = pitch;
  b[BodyIndex(PoseParameter::kRoll)] = roll;
  b[BodyIndex(PoseParameter::kHeight)] = heave;
  b[BodyIndex(PoseParameter::kLateral)] = lateral;
  return b;
}

inline constexpr std::array<double, 5> kZeroBody = {0, 0, 0, 0, 0};

inline Eigen::Vector3d Direction(double alpha_deg) {
  return Eigen::Vector3d(std::cos(alpha_deg * kDegToRad), std::sin(alpha_deg * kDegToRad), 0);
}

// ---- a general point for the probes ----------------------------------------------------------
//
// Every angle and offset non-zero, non-square intrinsics, a line set at 20 deg so that the X of
// the centre matters, and a pixel off the line, so that no Jacobian entry is zero by symmetry.

inline GroundPose ProbePose() {
  GroundPose p;
  p.yaw = 3.0;
  p.pitch = -12.0;
  p.roll = 2.0;
  p.height = 1.1;
  p.lateral = -0.4;
  return p;
}
inline constexpr double kProbeX = 0.7;
inline const double kProbeIntrinsics[4] = {500.0, 470.0, 330.0, 250.0};
inline const Eigen::Vector3d kProbeDirection = Direction(20.0);
inline constexpr double kProbeOffset = 0.9;
inline const Eigen::Vector2d kProbePixel(410.0, 300.0);
inline const Eigen::Vector2d kProbeVanishingPoint(360.0, 120.0);
inline constexpr double kProbeSigma = 0.7;
inline const std::array<double, 5> kProbeMount =
    MountBlock(/*yaw=*/0.03, /*pitch=*/-0.2, /*roll=*/0.02, /*height=*/1.3, /*lateral=*/0.25);
inline const std::array<double, 5> kProbeBody =
    Body(/*heading=*/0.05, /*pitch=*/0.01, /*roll=*/-0.015, /*heave=*/0.02, /*lateral=*/-0.1);
inline constexpr double kProbeCameraX = 1.2;

}  // namespace groundcal::problems
