// Ceres refinement of the closed form over all frames and line sets of a dataset (problems/).
//
// Parameter models:
//  - per_frame: every frame has its own pose (a rotation on ceres::QuaternionManifold and the
//    optical centre). A frame observes its yaw, pitch, roll, height and lateral from three
//    lines of a set (or two with a known lateral, which is then held); its X only with line
//    sets in two directions, and is otherwise held at camera_position.x. A frame of ground
//    points alone (situation e) is refined on the points themselves (their reprojection
//    error, which also observes X: the maximum-likelihood pose that cv::solvePnP ITERATIVE
//    finds too), not on the three lines they lie on.
//  - mount: one static mount (yaw, pitch, roll, height, lateral of the camera on the vehicle
//    standing level) shared by all frames, and per frame the body's motion (heading, pitch, roll,
//    heave, lateral). Each body component duplicates a mount component (body pitch + mount
//    pitch is what a frame sees, heading goes with yaw, heave with height), so the split is
//    fixed by the gauge:
//      * a body component with a prior sigma > 0 has a zero-mean prior: the mount is the pose
//        about which the body moves, observable from many frames;
//      * a body component with sigma 0 is held at 0 (a rigid body: the static mount alone);
//      * a body component with sigma = infinity has no prior: it is free per frame, and the
//        matching mount component is held at its seed (the mean closed-form value) and
//        reported as not observable.
//    By default heading and lateral wander have no prior (mount yaw and lateral not observable:
//    a straight drive cannot tell a yawed camera from a vehicle crabbing along the lane).
//    Ground points are refined as the lines they lie on (the model has no per-frame X).
// Shared blocks that can be freed: the line offsets (each line group of a set, its
// offset_groups or a line alone, shifts as one under a prior of sigma offset_sigma, the measured
// offsets' uncertainty; none is held, so the camera's lateral is known to where the lines are,
// sigma / sqrt(groups), and its sigma says so), and the intrinsics
// fx, fy, cx, cy (with ceres::SubsetManifold holding the others). Freed intrinsics act on
// pixels undistorted once with the dataset's intrinsics: exact without lens distortion,
// first-order with it.
// What the images observe: three concurrent image lines have five degrees of freedom, exactly
// a pose's, so one line set seen in a frame fixes that frame's pose and nothing more. A fourth
// line of the set adds one number, the cross-ratio of the offsets (projectively invariant, so
// it says nothing of the intrinsics); the offsets' prior fixes the rest of the offsets. The
// intrinsics need line sets in two directions (their vanishing directions are orthogonal in
// the ground, which ties K down over frames); with one direction they are not observable and
// the covariance reports no sigma.
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/dataset.h"
#include "groundcal/result.h"

namespace groundcal {

enum class RefineModel { kPerFrame, kMount };
const char* RefineModelName(RefineModel model);         // "per_frame", "mount"
RefineModel ParseRefineModel(const std::string& name);  // throws InputError

enum class LossType { kTrivial, kHuber, kCauchy, kSoftL1 };
const char* LossTypeName(LossType loss);          // "trivial", "huber", "cauchy", "soft_l1"
LossType ParseLossType(const std::string& name);  // throws InputError ("soft-l1" also taken)

enum class LinearSolver {
  kAuto,                  // Schur (dense) when frames share blocks and are not chained by
                          // temporal priors; sparse normal Cholesky otherwise
  kDenseSchur,            // frames eliminated, dense reduced system
  kSparseSchur,           // frames eliminated, sparse reduced system
  kIterativeSchur,        // conjugate gradients on the reduced system
  kSparseNormalCholesky,  // the whole normal equations, sparse
  kDenseQr,               // small problems only
};
const char* LinearSolverName(LinearSolver solver);
LinearSolver ParseLinearSolver(const std::string& name);  // throws InputError

constexpr double kNoPrior = std::numeric_limits<double>::infinity();

struct RefineOptions {
  // Parameter model (see above).
  RefineModel model = RefineModel::kPerFrame;

  // Robust loss on the pixel residuals, and its scale in pixels (residuals beyond it are
  // down-weighted). Trivial: plain least squares.
  LossType loss = LossType::kTrivial;
  double loss_scale = 1.0;

  // Pixel noise sigma (px) that whitens the pixel residuals and scales the reported sigma.
  // 0: estimated from the data (the closed-form residuals seed it, the refined residuals give
  // the a-posteriori value the covariance is scaled with).
  double pixel_sigma = 0.0;
  // Sigma of a measured vanishing point (px); 0: the pixel sigma.
  double vanishing_point_sigma = 0.0;

  // Shared blocks.
  bool estimate_offsets = false;  // line offsets free, under the offsets' prior (see above)
  bool free_fx = false;           // intrinsics free, each on its own
  bool free_fy = false;
  bool free_cx = false;
  bool free_cy = false;

  // Temporal smoothness between consecutive frames, as a random walk: sigma per sqrt(second)
  // of yaw, pitch, roll (deg) and height, lateral (m); 0 switches a component off. Acts on the
  // per-frame poses (per_frame: on the turn between frames about the camera's up, left and optical
  // axes, which is smooth at pitch +-90) or on the body motion (mount). Needs the frames' `time`.
  std::array<double, 5> temporal_sigma = {0.0, 0.0, 0.0, 0.0, 0.0};

  // Mount model: prior sigma of the body's motion (0: held at 0; kNoPrior: free, gauge on the
  // mount). Suspension travel of a car: ~1 deg pitch and roll, a few cm of heave.
  double body_pitch_sigma = 1.0;    // deg
  double body_roll_sigma = 1.0;     // deg
  double body_heave_sigma = 0.03;   // m
  double heading_sigma = kNoPrior;  // deg
  double lateral_sigma = kNoPrior;  // m

  // Solver.
  LinearSolver linear_solver = LinearSolver::kAuto;
  int threads = 1;
  int max_iterations = 100;
  double function_tolerance = 1e-8;  // relative change of the cost
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;

  // 1-sigma uncertainties from the covariance of the solution, scaled by the a-posteriori pixel
  // sigma when pixel_sigma is 0: by the Schur complement of the frames' blocks (linear in the
  // frames) when no temporal prior chains the frames, by ceres::Covariance otherwise.
  // Mount model without a temporal prior, 20 frames or more, every mount component observed (a
  // heading and a lateral prior given; a component held at its seed is off by its seed's error,
  // which reaches the others at second order, and the covariance's own is then kept): the
  // mount's covariance is the drive's own, the covariance of the mean of each frame's step on the
  // mount (its gradient with its body eliminated, through the covariance) from that series'
  // autocovariance (Newey-West, Andrews' bandwidth): a sandwich clustered by frame. It covers a
  // drive's mean body motion, which passes into the mount and which a road's waves keep
  // correlated over many frames, and pixel errors correlated along a line and between frames
  // (a road's texture), where the covariance alone assumes both independent. Over 20 rendered
  // 10 s drives of a class C road this sigma is 0.92-1.24 times the mount's scatter over the
  // drives (README, "calibrate"; benchmarks/mount_sigma_drives.sh). A body component that moved
  // more than 1.5 times its prior's sigma RMS is warned of (a prior that tight pulls the mount's
  // other numbers).
  bool covariance = true;

  // Throws InputError naming the option when something is out of range.
  void Check() const;
  // Frees exactly the intrinsics named ("fx", "fy", "cx", "cy"; empty names are skipped), the
  // others held. Throws InputError "<what>: 'k1' is not one of fx, fy, cx, cy".
  void SetFreeIntrinsics(const std::vector<std::string>& names, const std::string& what);
};

// The refinement of a calibration from a drive (groundcal calibrate, the Python module's
// calibrate) where the caller chose nothing else: one static mount with the body's motion per
// frame, a robust loss (Cauchy: at the Cramer-Rao bound with 10 % outliers, refine_test), and Ceres
// on every core (a 300-frame drive refined in 0.79 s on two, 1.04 s on one); the rest
// RefineOptions' defaults.
RefineOptions CalibrationDefaults();
// True when a line set's offsets are measured to offset_sigma > 0 (not exact): a calibration then
// refines them under that prior (estimate_offsets), so that their uncertainty reaches the mount's
// sigma.
bool OffsetsMeasured(const Dataset& dataset);

// Solves every frame in closed form, then refines all of them together. The result has
// method "refined", the refined `pose` and the closed-form `pose_closed_form` of every frame,
// `sigma` (with X's where the frame observes X), `rms_px`, `inliers` (points within 3 pixel sigma),
// and with the mount model the `mount` with its sigma. Frames the closed form cannot seed are
// seeded from their neighbours (temporal prior) or from the mount (mount model), or else reported
// with their error; when no frame can be seeded at all, every frame is reported failed with its
// reason (as SolveDataset does). Throws InputError for bad options, DegenerateError when the
// solver fails.
Result Refine(const Dataset& dataset, const RefineOptions& options = {},
              const std::string& dataset_name = "");

// The same, started from given poses instead of the closed form (a previous calibration, or a
// test's perturbed truth): `initial[i]`, where set, seeds frame i (and, with the mount model,
// the mean of the given poses seeds the mount). `initial` has one entry per frame.
Result Refine(const Dataset& dataset, const std::vector<std::optional<GroundPose>>& initial,
              const RefineOptions& options = {}, const std::string& dataset_name = "");

}  // namespace groundcal
