// Internal to problems/: how far the mean of a drive's per-frame series may lie from its
// expectation, from the series' own autocovariance.
//
// The refinement's covariance treats every pixel residual as independent with the refined
// sigma, and the mount model's zero-mean prior every frame's body motion as independent with
// the prior's sigma; its mount variance is then of order sigma^2 / n, a number from those
// assumptions. A road breaks both: its texture moves an edge the same way over many rows of a
// line and over consecutive frames, and a road wave takes many frames to pass, while the
// camera's lever arm ahead of the axle turns a mean body pitch into a mount height. So
// ComputeUncertainty gives the mount the covariance of the mean of each frame's step on the
// mount (the covariance times the frame's gradient), from that series' autocovariance
// (covariance.cc, DriveCovariance).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

namespace groundcal::problems {

// Frames needed before the series says more than the assumptions: below it the covariance's
// own answer is kept.
constexpr int kMinFramesForDriveVariance = 20;

// The variance of the mean of a stationary series, from its own autocovariance: Newey and
// West's Bartlett-weighted sum of the sample autocovariances (never negative), with Andrews'
// bandwidth for an AR(1) fitted to the series (Andrews 1991, "Heteroskedasticity and
// autocorrelation consistent covariance matrix estimation"). For independent samples it is the
// sample variance / n; for a series that wanders slowly it is up to n times more. Samples in
// time order; at least two.
double VarianceOfMean(const std::vector<double>& series);

// The covariance of the mean of a stationary series of vectors (all of one size), the same way,
// with the widest of the components' bandwidths, at most `max_lag` (the online calibrator's cap
// on the cost of a recomputation: lags beyond it are left out).
Eigen::MatrixXd CovarianceOfMean(const std::vector<Eigen::VectorXd>& series,
                                 int max_lag = std::numeric_limits<int>::max());

// The covariance of the sum of k consecutive terms of a stationary series of vectors, from its
// sample autocovariances (centred on the series' mean): sum over |lag| < k of (k - |lag|)
// Gamma_lag. For independent samples it is k times the sample covariance; for a series that
// wanders slowly up to k^2 times. What the online calibrator's change test compares the sum of
// its newest frames' scores with. Needs more than k samples (else an empty matrix).
Eigen::MatrixXd CovarianceOfSum(const std::vector<Eigen::VectorXd>& series, int k);

}  // namespace groundcal::problems
