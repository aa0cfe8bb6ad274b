// Helpers shared by the tests: matchers that print both sides, seeded random poses, and
// synthetic observations.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/closed_form.h"
#include "groundcal/pose.h"

namespace groundcal::testing {

// Passes when every entry of a and b differs by at most tol; prints both matrices otherwise.
template <typename A, typename B>
::testing::AssertionResult MatrixNear(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b,
                                      double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "shapes differ";
  }
  const double diff = (a - b).cwiseAbs().maxCoeff();
  if (diff <= tol) return ::testing::AssertionSuccess();
  std::ostringstream out;
  out << "max difference " << diff << " > " << tol << "\nactual:\n" << a << "\nexpected:\n" << b;
  return ::testing::AssertionFailure() << out.str();
}

// Path of a file in the source tree.
std::string SourcePath(const std::string& relative);

// The worked example of worked-example.md / geometry.md.
Eigen::Matrix3d WorkedExampleK();
GroundPose WorkedExamplePose();

// A pose drawn uniformly from yaw +-10 deg, pitch -30..+5 deg, roll +-10 deg, height 0.2..3 m,
// lateral +-1 m (the ranges of the round-trip tests).
GroundPose RandomPose(std::mt19937_64& rng);

// The view of a line set through `pose`: for each offset, points at the given distances ahead
// of the camera along the line that are in front of the camera and inside the image (with
// `margin` pixels of slack), with Gaussian noise of `sigma` px added. With `vanishing_point`,
// the exact vanishing point is attached. Lines with fewer than `min_points` visible points are
// left out.
LineSetView SyntheticView(const Eigen::Matrix3d& K, int width, int height, const GroundPose& pose,
                          const std::string& name, double direction_deg,
                          const std::vector<double>& offsets, const std::vector<double>& distances,
                          double sigma, std::mt19937_64* rng, bool vanishing_point = false,
                          int min_points = 2, double margin = 0.0);

// Largest absolute difference of each pose number: angles in degrees, lengths in metres.
struct PoseDiff {
  double angle_deg = 0.0;
  double length_m = 0.0;
};
PoseDiff MaxDifference(const GroundPose& a, const GroundPose& b);

}  // namespace groundcal::testing
