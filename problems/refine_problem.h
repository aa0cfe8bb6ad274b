// Internal to problems/: the state of one refinement and the steps that Refine() runs on it, in
// this order (refine.cc), each a free function as in Ceres' bundle_adjuster:
//   SeedFrames        seeding.cc          closed-form (or given) seed of every frame
//   SetWhitening      pixel_noise.cc      the pixel sigma the residuals are whitened with
//   BuildProblem      problem_builder.cc  parameter blocks, manifolds, gauge, residuals, priors
//   SolveProblem      solver_options.cc   linear solver, elimination ordering, ceres::Solve
//   EstimateNoise     pixel_noise.cc      a-posteriori pixel sigma, the covariance's scale
//   ComputeUncertainty covariance.cc      sigma of every frame and of the mount
//   MakeResult        refine_result.cc    the Result
// The options live in refine.h (checked by refine_options.cc); which blocks are held is the
// gauge of problem_builder.cc.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"

namespace groundcal::problems {

// Everything the problem holds for one frame. Its parameter blocks live here, at stable
// addresses: the vector of frames is sized once, before any block is added.
class ReweightedLine;  // line_residuals.h

struct FrameState {
  const Frame* frame = nullptr;
  std::vector<LineSetView> views;           // ideal pixels
  std::vector<std::vector<double*>> lines;  // shift block of each line of each view (its group's)
  // per_frame, a frame of ground points alone (situation e): the points, pixels undistorted.
  // They are refined as points, not as the lines they lie on, so that they observe X as well.
  std::vector<GroundPointObservation> points;
  std::optional<ClosedFormSolution> closed_form;  // the frame's closed form
  std::optional<ClosedFormSolution> seed;  // what starts the refinement: the closed form or the
                                           // given initial pose
  std::string error;                       // why the frame is not refined
  std::vector<std::string> warnings;       // line sets left out of a refined frame, and why
  bool two_directions = false;             // line sets in two directions
  bool x_observed = false;                 // X observable: two directions, or ground points
  bool in_problem = false;
  double quaternion[4] = {1, 0, 0, 0};                  // per_frame: R_gc (w, x, y, z)
  double centre[3] = {0, 0, 0};                         // per_frame: optical centre in G
  double body[5] = {0, 0, 0, 0, 0};                     // mount: body motion (pose_models.h)
  std::vector<ceres::ResidualBlockId> pixel_residuals;  // point-to-line blocks (1 or n points)
};

// The data of one refinement: the frames, the shared blocks, and the ceres::Problem built on
// them. Not copyable (the problem points into it).
struct RefineProblem {
  RefineProblem(const Dataset& d, const RefineOptions& o) : dataset(d), options(o) {}
  RefineProblem(const RefineProblem&) = delete;
  RefineProblem& operator=(const RefineProblem&) = delete;

  const Dataset& dataset;
  const RefineOptions& options;
  std::vector<FrameState> frames;
  // The lines' offsets are the dataset's (the views' offsets) plus their group's shift: one block
  // per group of each set, 0 unless refined; the lines of ground points (situation e) are exact,
  // and share the constant block zero_shift.
  std::vector<std::vector<double>> set_shifts;  // per dataset line set, per group
  std::vector<std::vector<int>> line_groups;    // per set, each line's group (GroupOfLines)
  double zero_shift = 0.0;
  double intrinsics[4] = {0, 0, 0, 0};        // fx, fy, cx, cy
  double mount[5] = {0, 0, 0, 0, 0};          // mount model: the mount (pose_models.h)
  std::array<bool, 5> mount_held{};           // mount components held (gauge): unobservable
  double sigma_px = 1.0;                      // whitening of the pixel residuals
  double sigma_vp = 1.0;                      // whitening of the vanishing points
  std::unique_ptr<ceres::LossFunction> loss;  // shared by the pixel residuals; null: trivial
  std::vector<std::unique_ptr<ceres::Manifold>> manifolds;
  std::unique_ptr<ceres::Problem> problem;
  // The lines' blocks, reweighted for the robust loss (SolveProblem); not owned (the problem's).
  std::vector<std::pair<ceres::ResidualBlockId, ReweightedLine*>> reweighted;

  bool per_frame() const { return options.model == RefineModel::kPerFrame; }
  // True when some frame is in the problem; false when nothing seeds the refinement (then the
  // steps after BuildProblem do nothing, and every frame is reported failed with its reason).
  bool AnyFrameInProblem() const;
  // Pose blocks of a frame, for the residuals: (quaternion, centre) or (mount, body).
  double* BlockA(FrameState& f) { return per_frame() ? f.quaternion : mount; }
  double* BlockB(FrameState& f) { return per_frame() ? f.centre : f.body; }
  // The frame's camera pose R_gc, t from its blocks.
  std::pair<Eigen::Matrix3d, Eigen::Vector3d> CameraPose(const FrameState& f) const;
};

// True when a temporal prior chains consecutive frames (some temporal_sigma > 0).
bool HasTemporalPrior(const RefineOptions& options);

// seeding.cc: the frames' views and offset blocks, their closed forms and seeds (the given
// initial pose where set; `initial` may be null).
void SeedFrames(const std::vector<std::optional<GroundPose>>* initial, RefineProblem* p);
// Indices of the frames that have a seed.
std::vector<int> SeededFrames(const RefineProblem& p);
// What seeds frame i: its own seed, else with a temporal prior the nearest seeded frame's, else
// null. `seeded` is SeededFrames(p), not empty.
const ClosedFormSolution* FrameSeed(const RefineProblem& p, size_t i,
                                    const std::vector<int>& seeded);
// The mount model's seed: the component-wise median of the frames' seeds (a mount block).
std::array<double, 5> MountSeed(const RefineProblem& p, const std::vector<int>& seeded);

// pixel_noise.cc.
void SetWhitening(RefineProblem* p);
// A frame's pixel residuals in pixels (without the loss).
std::vector<double> PixelResiduals(const RefineProblem& p, const FrameState& f);
struct NoiseEstimate {
  double a_posteriori_sigma = 0.0;  // px, from the refined residuals
  double covariance_scale = 1.0;    // (a-posteriori sigma / sigma_px)^2 when it is estimated
};
NoiseEstimate EstimateNoise(const RefineProblem& p, const ceres::Solver::Summary& summary);

// problem_builder.cc. The mount model's prior sigma (deg or m; 0: held; kNoPrior: free) of the
// body component that duplicates mount component `parameter`.
double BodySigma(const RefineOptions& options, PoseParameter parameter);
// The weights 1 / sigma (radians, m) of the mount model's zero-mean body prior, in the body
// block's order; 0 for a component without one (sigma 0: held; kNoPrior: free).
std::array<double, 5> BodyPriorWeights(const RefineOptions& options);
// Mount model, after the solve: a body component that moved more than 1.5 times its prior's
// sigma RMS over the drive is warned of (a zero-mean prior far tighter than the motion fights
// the pixels: a heading prior of 0.3 deg on a heading that wandered 0.6 deg RMS pulled the
// mount's pitch 0.04 deg), with the option to set. Needs this many frames in the problem.
constexpr int kMinFramesForTightPriorWarning = 20;
void WarnOfTightPriors(const RefineProblem& p);
// The mount model's gauge (refine.h): a body component of sigma 0 is held at 0 (`body_held`, in
// the body block's order), one without a prior (infinity) is free and holds its mount component
// (p->mount_held). Adds the mount block at its current value with those components constant, and
// returns the manifold that holds the bodies' (null when none is held, or all: the caller then
// holds each body block constant). AddMountBlocks and the online calibrator's problem use it.
ceres::Manifold* AddMountBlock(RefineProblem* p, std::array<bool, 5>* body_held);
// The robust loss of that type and scale (whitened units); null for the trivial loss.
std::unique_ptr<ceres::LossFunction> MakeLoss(LossType type, double scale);
// A frame's pixel residuals (its lines, vanishing points and, per_frame, ground points) on its
// blocks, the shared ones and the shared loss; the lines' blocks are listed in `reweighted`.
// BuildProblem adds every frame's; the online calibrator one frame at a time.
void AddObservations(RefineProblem* p, FrameState* f);
// When no frame has a seed, the problem is left without frames and each
// frame's error says that nothing seeds the refinement.
void BuildProblem(RefineProblem* p);

// solver_options.cc: throws InputError for invalid solver options, DegenerateError when the
// solution is not usable.
// The options' iterations, tolerances and threads, silent (SolverOptions' start; the online
// calibrator's window solve).
ceres::Solver::Options SolverLimits(const RefineOptions& options);
// The options for ceres::Solve (non-const: the elimination ordering names the blocks).
ceres::Solver::Options SolverOptions(RefineProblem& p);
// With a robust loss, the lines' blocks are solved by reweighting (LinePointsResidual), at most
// this many solves (each of at most max_iterations, all together too).
constexpr int kMaxReweightings = 50;
ceres::Solver::Summary SolveProblem(RefineProblem* p);

// covariance.cc: 1-sigma of every frame (nullopt for a frame not in the problem) and of the
// mount, scaled by `covariance_scale`; empty when options.covariance is off or the covariance is
// not available (`error` says why).
enum class CovarianceMethod {
  kAuto,   // the Schur complement when frames share only the shared blocks (no temporal prior
           // chains them), ceres::Covariance otherwise
  kCeres,  // ceres::Covariance always (for tests)
};
// A number whose variance is not a finite number >= 0 has no sigma: the frame's (or the mount's)
// sigma is then left out (the result's has all five numbers; X alone may be absent), and
// frame_warnings[i] (or mount_warning) says which numbers and their variances.
struct Uncertainty {
  std::vector<std::optional<GroundPose>> frame_sigma;
  std::optional<GroundPose> mount_sigma;
  std::vector<std::string> frame_warnings;  // per frame; empty: none
  std::string mount_warning;
  std::string error;
};
Uncertainty ComputeUncertainty(const RefineProblem& p, double covariance_scale,
                               CovarianceMethod method);

// refine_result.cc.
Result MakeResult(const RefineProblem& p, const NoiseEstimate& noise,
                  const Uncertainty& uncertainty, const std::string& name);

// refine.cc: Refine() with the covariance method chosen (`initial` may be null).
Result RefineWith(const Dataset& dataset, const std::vector<std::optional<GroundPose>>* initial,
                  const RefineOptions& options, const std::string& dataset_name,
                  CovarianceMethod method);

}  // namespace groundcal::problems
