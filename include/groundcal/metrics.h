// Errors against truth (geometry.md, "Ground-point error").
#pragma once

#include <Eigen/Core>
#include <vector>

#include "groundcal/closed_form.h"
#include "groundcal/pose.h"

namespace groundcal {

// estimate - truth per parameter: degrees (yaw wrapped to (-180, 180]) and metres.
struct PoseError {
  double yaw = 0.0, pitch = 0.0, roll = 0.0;  // deg
  double height = 0.0, lateral = 0.0;         // m
};
PoseError PoseDifference(const GroundPose& estimate, const GroundPose& truth);

struct GroundPointOptions {
  int count = 20;       // points from near to far along X
  double x_near = 2.0;  // m ahead of the camera
  double x_far = 20.0;  // m ahead of the camera
  double y = 0.0;       // their Y, m
};

// A ground point seen through the true pose and back-projected with the estimated one.
struct GroundPointError {
  double x = 0.0;           // the point's X, m
  bool ok = false;          // false when the estimated ray does not reach the ground
  double error = 0.0;       // Euclidean distance, m
  double paper_eq17 = 0.0;  // the paper's eq. (17): sqrt(dX^2 + dY^2 + dZ^2) / 3
};

// Points the true pose does not see are skipped; `camera_x` is the X of poses without x.
std::vector<GroundPointError> GroundPointErrors(const Eigen::Matrix3d& K, const GroundPose& truth,
                                                const GroundPose& estimate, double camera_x,
                                                const GroundPointOptions& options = {});

// The Cramer-Rao lower bound (geometry.md, "Accuracy limit") of (yaw, pitch, roll in degrees,
// height, lateral in metres) for iid Gaussian noise of `sigma` px perpendicular to the lines:
// sigma^2 (J^T J)^-1, with J the Jacobian of the point-to-line residuals of the views' points
// (ideal pixels) at the true pose. Throws DegenerateError when J^T J is singular (a parameter is
// not observable from these points).
Eigen::Matrix<double, 5, 5> CramerRaoBound(const Eigen::Matrix3d& K, const GroundPose& truth,
                                           const std::vector<LineSetView>& views, double sigma);

struct ErrorStats {
  int count = 0;
  double mean = 0.0, rms = 0.0, median = 0.0, p95 = 0.0, max = 0.0;  // max of |value|
};
// Statistics of signed values: mean of the values; RMS, median, 95th percentile and max of
// their absolute values.
ErrorStats ComputeStats(const std::vector<double>& values);

}  // namespace groundcal
