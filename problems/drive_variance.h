// Internal to problems/: how far a drive's mean body motion may lie from zero, from the drive's
// own body motion.
//
// The mount model's zero-mean prior treats each frame's body motion as independent, so its
// covariance gives the mount a variance of sigma_prior^2 / n from the prior alone. A car's body
// motion is neither independent from frame to frame (a road wave takes many frames to pass)
// nor of the prior's size, and over a short drive its mean, which passes into the mount, is
// what limits the mount, directly and through the mount components it is coupled to (the
// camera's lever arm ahead of the axle turns a mean body pitch into a mount height).
// ComputeUncertainty therefore replaces the prior's share of the mount's covariance by the
// covariance of the body series' own mean as it reaches the mount, from its autocovariance.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace groundcal::problems {

// Frames needed before the body series says more than the prior: below it the prior's
// sigma^2 / n is kept.
constexpr int kMinFramesForDriveVariance = 20;

// The variance of the mean of a stationary series, from its own autocovariance: Newey and
// West's Bartlett-weighted sum of the sample autocovariances (never negative), with Andrews'
// bandwidth for an AR(1) fitted to the series (Andrews 1991, "Heteroskedasticity and
// autocorrelation consistent covariance matrix estimation"). For independent samples it is the
// sample variance / n; for a series that wanders slowly it is up to n times more. Samples in
// time order; at least two.
double VarianceOfMean(const std::vector<double>& series);

// The covariance of the mean of a stationary series of vectors (all of one size), the same way,
// with the widest of the components' bandwidths.
Eigen::MatrixXd CovarianceOfMean(const std::vector<Eigen::VectorXd>& series);

}  // namespace groundcal::problems
