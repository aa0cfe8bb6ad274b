// Internal to problems/: the covariance of a solved refinement, two ways.
//
// ComputeUncertainty (refine_problem.h) takes the Schur complement when the problem has the
// shape for it (every residual touches at most one frame's blocks: no temporal prior chains the
// frames), and ceres::Covariance (SPARSE_QR) otherwise; CovarianceMethod::kCeres forces the
// latter, so that tests can compare the two on one problem.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "pose_models.h"
#include "refine_problem.h"

namespace groundcal::problems {

// The covariance the sigma are read from, unscaled (whitened residuals), each block in its own
// numbers (ambient coordinates) except the per-frame rotation, which stays in its 3-number
// tangent space:
//   per_frame: frame_joint[i] is 6 x 6 (rotation tangent 3, centre 3);
//   mount:     frame_joint[i] is 10 x 10 (mount 5, body 5), and `mount` the mount's 5 x 5.
// Held components have zero rows and columns. frame_joint[i] is empty for a frame not in the
// problem.
// Mount model, by the Schur complement (empty otherwise), for the drive's covariance
// (MountSigma): mount_shared is the mount's rows (its own 5 numbers) of the covariance of the
// free shared blocks (mount, freed intrinsics, refined offsets) by their tangent columns;
// frame_score[i] frame i's gradient by those columns with its body eliminated (empty for a frame
// whose body is held whole); unowned_information the information of the residuals of no frame
// (the offsets' priors) on them. Whitened, as the rest.
struct JointCovariance {
  std::vector<Eigen::MatrixXd> frame_joint;
  Eigen::MatrixXd mount;
  Eigen::MatrixXd mount_shared;
  std::vector<Eigen::VectorXd> frame_score;
  Eigen::MatrixXd unowned_information;
};

enum class CovarianceStatus {
  kOk,
  kSingular,      // some parameter is not observable; `error` says so
  kNotApplicable  // (Schur only) a residual links two frames' blocks, or the evaluation failed
};

// By the Schur complement of the frames' blocks, in time linear in the frames. per_frame: the
// rotation-centre cross terms are kept.
CovarianceStatus SchurCovariance(const RefineProblem& p, JointCovariance* covariance,
                                 std::string* error);

// 1-sigma of the five pose numbers (deg, m) from their covariance (radians, m), in PoseParameter
// order; none when one of them has no sigma (the result's sigma has all five), with the reason
// in `warning` (and the log). Components in `held` (the mount's unobservable ones) are not
// looked at: their sigma is NaN (not observed).
std::optional<GroundPose> SigmaOf(const Eigen::Matrix<double, 5, 5>& cov, const std::string& what,
                                  std::string* warning, const std::array<bool, 5>& held = {});

// Mount model: the Jacobian of a frame's five pose numbers (PoseParameter order; radians, m) by
// its mount and body blocks (10 columns, the mount's first), by central differences.
Eigen::Matrix<double, 5, 10> MountPoseJacobian(const MountPose& model, const double* mount,
                                               const double* body);

// By ceres::Covariance of the whole problem. per_frame: the rotation-centre cross terms are not
// computed (left at zero; they do not enter any sigma).
CovarianceStatus CeresCovariance(const RefineProblem& p, JointCovariance* covariance,
                                 std::string* error);

}  // namespace groundcal::problems
