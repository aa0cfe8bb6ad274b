// The online calibrator (online.h): a fixed-lag smoother of the mount model. The window's frames
// are FrameStates of one RefineProblem that lives as long as the calibration (until a reset),
// built with the batch's own pieces: SeedFrames on each new frame alone (its views, closed form
// and the batch's reasons for not using it), AddObservations (its residuals), MotionPrior, the
// reweighting of the lines' blocks for a robust loss. What leaves the window becomes a Gaussian
// prior on the mount (MountPriorResidual).
#include "groundcal/online.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <sstream>
#include <unordered_set>
#include <utility>

#include "covariance.h"
#include "drive_variance.h"
#include "groundcal/error.h"
#include "line_residuals.h"
#include "pose_models.h"
#include "prior_residuals.h"
#include "refine_problem.h"

namespace groundcal {
namespace {

using Matrix5 = Eigen::Matrix<double, 5, 5>;
using Vector5 = Eigen::Matrix<double, 5, 1>;

// The marginalised frames' say on the mount: 0.5 |F (m - mean)|^2, F^T F their information (in
// the mount block's order, whitened). Changed in place between solves.
class MountPriorResidual : public ceres::SizedCostFunction<5, 5> {
 public:
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Vector5> m(parameters[0]);
    Eigen::Map<Vector5> r(residuals);
    r = factor_ * (m - mean_);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 5, 5, Eigen::RowMajor>> j(jacobians[0]);
      j = factor_;
    }
    return true;
  }
  void Set(const Matrix5& information, const Vector5& mean) {
    const Eigen::SelfAdjointEigenSolver<Matrix5> eig(information);
    factor_ =
        eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * eig.eigenvectors().transpose();
    mean_ = mean;
  }

 private:
  Matrix5 factor_ = Matrix5::Zero();
  Vector5 mean_ = Vector5::Zero();
};

// The inverse of a symmetric matrix on the components not `held` (zero rows and columns there);
// false when that part is not positive definite.
bool InverseOnFree(const Matrix5& m, const std::array<bool, 5>& held, Matrix5* inverse) {
  std::vector<int> free;
  for (int k = 0; k < 5; ++k) {
    if (!held[k]) free.push_back(k);
  }
  inverse->setZero();
  if (free.empty()) return true;
  const int n = static_cast<int>(free.size());
  Eigen::MatrixXd sub(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) sub(i, j) = m(free[i], free[j]);
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(sub);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
      !(ldlt.vectorD().minCoeff() > 1e-12 * std::max(1.0, ldlt.vectorD().maxCoeff()))) {
    return false;
  }
  const Eigen::MatrixXd inv = ldlt.solve(Eigen::MatrixXd::Identity(n, n));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) (*inverse)(free[i], free[j]) = inv(i, j);
  }
  return true;
}

// The sigma of the mean over T seconds of a motion whose autocorrelation is exp(-|t| / tau) (an
// Ornstein-Uhlenbeck process), over its sigma: the root of 2x - 2x^2 (1 - exp(-1/x)), x = tau / T
// (2 tau / T for T >> tau).
double MeanSigmaFactor(double tau, double seconds) {
  if (!(tau > 0.0)) return 0.0;
  const double x = tau / seconds;
  return std::sqrt(2.0 * x - 2.0 * x * x * (1.0 - std::exp(-1.0 / x)));
}

std::string Format(double value, int precision = 3) {
  std::ostringstream out;
  out.precision(precision);
  out << value;
  return out.str();
}

}  // namespace

void OnlineOptions::Check() const {
  refine.Check();
  const auto fail = [](const std::string& what) { throw InputError(what); };
  if (refine.model != RefineModel::kMount)
    fail("model: the online calibrator is of the mount model");
  if (problems::HasTemporalPrior(refine))
    fail("temporal_sigma: not supported online (set every one to 0)");
  if (refine.estimate_offsets) fail("estimate_offsets: not supported online");
  if (refine.free_fx || refine.free_fy || refine.free_cx || refine.free_cy) {
    fail("free intrinsics: not supported online");
  }
  if (window < 2) fail("window: must be at least 2 frames");
  if (min_frames < 1) fail("min_frames: must be at least 1");
  for (const PoseParameter q : kAllPoseParameters) {
    const double t = target_sigma[Index(q)];
    if (!(t > 0.0)) {
      fail(std::string("target_sigma.") + PoseParameterName(q) + ": must be > 0 (" +
           PoseParameterUnit(q) + ")");
    }
  }
  if (!(correlation_time >= 0.0 && std::isfinite(correlation_time))) {
    fail("correlation_time: must be a number of seconds >= 0");
  }
  if (confirm_frames < 1) fail("confirm_frames: must be at least 1");
  if (change_frames < 2 || change_frames >= window) {
    fail("change_frames: must be at least 2 and fewer than the window's " + std::to_string(window));
  }
  if (!(change_threshold > 0.0 && std::isfinite(change_threshold))) {
    fail("change_threshold: must be a positive number");
  }
  if (!(change_calibration >= 0.0 && std::isfinite(change_calibration))) {
    fail("change_calibration: must be a number >= 0");
  }
  if (!(memory > 0.0 && std::isfinite(memory))) fail("memory: must be a number of seconds > 0");
  if (!(detect_seconds >= 0.0 && std::isfinite(detect_seconds))) {
    fail("detect_seconds: must be a number of seconds >= 0");
  }
  if (process_noise) {
    for (const PoseParameter q : kAllPoseParameters) {
      const double v = (*process_noise)[Index(q)];
      if (!(v >= 0.0 && std::isfinite(v))) {
        fail(std::string("process_noise.") + PoseParameterName(q) + ": must be >= 0 (" +
             PoseParameterUnit(q) + "/sqrt(s))");
      }
    }
  }
  if (change_confirm < 1) fail("change_confirm: must be at least 1");
  for (const MountLimit& limit : limits) {
    if (std::isnan(limit.min) || std::isnan(limit.max) || !(limit.min <= limit.max)) {
      fail(std::string("limits.") + PoseParameterName(limit.parameter) +
           ": needs min <= max, got [" + Format(limit.min) + ", " + Format(limit.max) + "]");
    }
  }
}

namespace {

using problems::FrameState;
using problems::RefineProblem;

// One frame of the window: its observations (the FrameState points to them) and what the last
// pass over the window computed at the current solution.
struct WindowFrame {
  Frame frame;
  FrameState state;
  GroundPose closed_form;
  ceres::ResidualBlockId motion_prior = nullptr;
  // Every residual block of the frame (its lines, slopes and vanishing points, and its motion
  // prior): the blocks of its body, with what evaluating them takes, looked up once.
  struct Block {
    ceres::ResidualBlockId id;
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    problems::ReweightedLine* line;  // a line's block (reweighted for a robust loss), or null
    std::vector<double*> parameters;
  };
  std::vector<Block> blocks;
  int points = 0;  // its pixel residuals: the lines' points, a slope's 1, a vanishing point's 2
  Matrix5 information = Matrix5::Zero();   // S: on the mount, the body eliminated
  Vector5 score = Vector5::Zero();         // s: the gradient on the mount, the body eliminated
  Matrix5 body_inverse = Matrix5::Zero();  // H_bb^-1 (held components 0)
  Matrix5 body_mount = Matrix5::Zero();    // H_bm
  // The coupling with the line groups' offsets (5 x groups, mount block's rows): H_mo -
  // H_mb H_bb^-1 H_bo, and H_bo; the offsets are held at the dataset's, uncertain by offset_sigma.
  Eigen::MatrixXd offset_coupling;
  Eigen::MatrixXd body_offset;
  double chi2 = 0.0;  // its whitened pixel residuals, squared
  // For the window's Gauss-Newton step: the gradient on the body, the frame's cost (its pixel
  // residuals, robust where they have a loss, and its motion prior), and the mount these were
  // evaluated at.
  Vector5 body_gradient = Vector5::Zero();
  double cost = 0.0;
  Vector5 evaluated_at = Vector5::Zero();
  // The frame's Gauss-Newton blocks by (mount, body) where it was last linearised (Evaluate), the
  // point, and the frames since: between linearisations its gradient is carried to the current
  // point through them (Refresh).
  Eigen::Matrix<double, 10, 10> hessian = Eigen::Matrix<double, 10, 10>::Zero();
  Eigen::Matrix<double, 10, 1> gradient = Eigen::Matrix<double, 10, 1>::Zero();
  Eigen::Matrix<double, 10, 1> linearised_at = Eigen::Matrix<double, 10, 1>::Zero();
  int age = 0;               // frames since it came into the window
  int since_linearised = 0;  // frames since its last Evaluate
};

// Ceres' cost 1/2 |r|^2 of a residual block, or 1/2 rho(|r|^2) under its loss; `scale` receives
// sqrt(rho'), which scales its residuals and Jacobian as iteratively reweighted least squares
// does (the lines' blocks carry their weights in themselves: no loss of their own).
double BlockCost(const ceres::LossFunction* loss, const Eigen::VectorXd& r, double* scale) {
  const double s = r.squaredNorm();
  if (loss == nullptr) {
    *scale = 1.0;
    return 0.5 * s;
  }
  double rho[3];
  loss->Evaluate(s, rho);
  *scale = std::sqrt(std::max(rho[1], 0.0));
  return 0.5 * rho[0];
}

}  // namespace

struct OnlineCalibrator::State {
  State(const Dataset& h, const OnlineOptions& o) : header(h), options(o), seeding_dataset(h) {}

  Dataset header;
  OnlineOptions options;
  Dataset seeding_dataset;  // the header and one frame: what the batch's seeding takes
  // The sequence's rules in bounded memory (a stream has no end): the frame's own
  // (Frame::Check), an id not among the newest kRecentIds, a time not before the last one.
  static constexpr std::size_t kRecentIds = 10000;
  std::unordered_set<std::string> recent_ids;
  std::deque<std::string> recent_order;
  std::optional<double> newest_time;
  void CheckSequence(const Frame& frame);
  // The pixel sigma that whitens the residuals: the first frame's closed form's (SetWhitening),
  // at least kMinWhiteningSigma, then once, at kRewhitenFrames frames, the window's own (its
  // refined residuals, robust with a loss); the window is then solved again from its frames with
  // it. One frame sees no noise where its closed form fits its points exactly (situations a, c,
  // d: a whitening of 1e-6 px let the body's priors weigh nothing, and the Schur complements lost
  // every digit).
  static constexpr double kMinWhiteningSigma = 0.05;
  static constexpr int kRewhitenFrames = 20;
  bool rewhitened = false;
  void Rewhiten();
  double sigma_px = 0.0;  // whitening, from the first used frame (0: not yet)
  double sigma_vp = 0.0;

  // The smoother, rebuilt by Reset().
  std::unique_ptr<RefineProblem> p;
  std::deque<std::unique_ptr<WindowFrame>> window;
  ceres::Manifold* body_manifold = nullptr;
  std::array<bool, 5> body_held{};  // in the body block's order
  MountPriorResidual* prior = nullptr;
  Matrix5 prior_information = Matrix5::Zero();
  Vector5 prior_mean = Vector5::Zero();
  std::array<double, 5> closed_form_sum{};  // mount block's order, radians: held components' mean
  int frames_used = 0;                      // since the last reset
  double chi2_marginalised = 0.0;
  long points_marginalised = 0;
  std::deque<Eigen::VectorXd> scores;  // the marginalised frames' (newest kOnlineScoreHistory)
  Eigen::MatrixXd score_mean_cov;      // CovarianceOfMean of the score series (at the last update)
  // The change test's sums: change_frames, twice, four times as many ... while fewer than the
  // window; and each one's CovarianceOfSum under a steady mount, from the series without its
  // newest change_windows.back() frames (a knock's own scores would hide it).
  std::vector<int> change_windows;
  std::vector<Eigen::MatrixXd> score_sum_covs;
  static constexpr int kChangeSums = 8;
  // The drive's own z^2 (the test's values while valid or invalid), the newest
  // kOnlineScoreHistory, once they are older than the longest sum (the newer ones wait in
  // change_pending: they may hold a knock); the threshold they set, recomputed every
  // kThresholdPeriod frames. They outlive a reset: they are the road's, not the mount's.
  std::deque<double> change_history;
  std::deque<double> change_pending;
  double change_threshold = 0.0;
  int threshold_age = 0;
  static constexpr int kThresholdPeriod = 10;
  static constexpr std::size_t kMinChangeHistory = 200;
  static constexpr double kEarlyThresholdFactor = 1.5;
  double ChangeThreshold();
  void RecordChange(double z2);
  // The process noise's effect: per mount component (mount block's order) the sum of the
  // marginalised frames' weights in the prior and of their squares (1 each without a walk: their
  // count), which the drive's covariance and the sigma floor take as the frames the prior holds.
  std::array<double, 5> prior_weight{};
  std::array<double, 5> prior_weight_sq{};
  long marginalised = 0;  // frames marginalised since the reset (body_square_sum's)
  // The used frames' interval (s), over the whole stream (kUntimedFramesPerSecond without times),
  // pauses left out (an interval over kPauseIntervals times the mean of the first
  // kMinIntervalsForPause or more).
  static constexpr double kPauseIntervals = 10.0;
  static constexpr long kMinIntervalsForPause = 5;
  double interval_sum = 0.0;
  long interval_count = 0;
  std::optional<double> previous_time;
  double FrameInterval() const;
  // The random walk's sigma per sqrt(s), mount block's order (radians or m).
  Vector5 ProcessNoise() const;
  void ApplyProcessNoise();
  int series_length = 0;                 // of the series those two came from
  int recomputed_at = -1;                // frames_used when they were computed
  Matrix5 covariance = Matrix5::Zero();  // the mount's information inverse (unscaled)
  // The line groups: index of each set's first group among all, their offsets' sigma.
  std::vector<int> first_group;
  std::vector<double> group_sigma;
  Eigen::MatrixXd offset_coupling_marginalised;  // 5 x groups
  std::array<double, 5> body_square_sum{};  // the marginalised frames' bodies squared (body order)
  std::optional<double> first_time;         // of the first used frame since the reset
  std::optional<double> last_time;

  // The state machine.
  TrackState state = TrackState::kCalibrating;
  int run = 0;         // frames in a row that meet the condition for the next state
  int change_run = 0;  // frames in a row the change test fired
  int unseen_run = 0;  // frames in a row valid or invalid with a change the test would not see
  std::string reset_reason;

  void Reset();
  void AddFrame(std::unique_ptr<WindowFrame> w);
  void Marginalise();
  // The window's solve: one Gauss-Newton step on the Schur complement of the bodies (every frame
  // evaluated at the current point, the step halved until the cost falls), or, when that does not
  // lower the cost, Ceres' own solve of the window problem.
  // True when the Gauss-Newton step ran: every frame was evaluated (at the point it started from).
  bool Solve();
  bool GaussNewtonStep();
  void CeresSolve();
  // The window's cost at the current point: the frames' and the prior's.
  double WindowCost() const;
  double FrameCost(const WindowFrame& w, double* chi2 = nullptr) const;
  void Evaluate(WindowFrame* w) const;
  // The frame's numbers on the mount from its blocks (hessian) and a gradient by (mount, body).
  void Reduce(WindowFrame* w, const Eigen::Matrix<double, 10, 1>& gradient) const;
  // The frame at the current point without evaluating its Jacobians: its gradient carried there
  // from its last linearisation, its cost and chi2 evaluated (plain doubles).
  void Refresh(WindowFrame* w) const;
  // Whether a frame is linearised (and its lines reweighted) again this frame: the newest
  // kFreshFrames at every frame, the others every kRelinearisePeriod-th.
  static bool Due(const WindowFrame& w);
  static constexpr int kFreshFrames = 4;
  static constexpr int kRelinearisePeriod = 10;
  // After Ceres' solve (`all_fresh` false), Evaluate on every frame; after the Gauss-Newton step,
  // which took every frame's numbers, nothing. Then every frame is a frame older.
  void EvaluateWindow(bool all_fresh);
  // The global index of a line group's shift block; -1 for another block.
  int GroupOf(const double* block) const;
  long ceres_solves = 0;  // frames whose step fell back on Ceres' solve (VLOG(1) at the end)
  void UpdateScoreStatistics();
  // The frame into the smoother (`check`: its rules and place in the sequence first).
  OnlineEstimate Process(const Frame& frame, bool check = true);
  std::vector<Eigen::VectorXd> ScoreSeries() const;
  // The mount's covariance (mount block's order): the data's (below) and the offsets' held at
  // the dataset's values, A diag(offset_sigma^2) A^T with A = d mount / d offsets.
  Matrix5 MountCovariance(double scale) const;
  Matrix5 MountCovarianceOfData(double scale) const;
  // d mount / d offsets (5 x groups), from every frame's coupling.
  Eigen::MatrixXd MountByOffsets() const;
  // The mount's sigma (PoseParameter order, deg and m) at least its floor: a body component's
  // prior sigma until T = 2 correlation_time seconds are driven since the reset, then the motion's
  // RMS (the bodies') times the standard deviation of the mean over T of a unit Ornstein-Uhlenbeck
  // process of that correlation time (online.h). 0 for a component without a prior.
  double SigmaFloor(PoseParameter q) const;
  static constexpr double kUntimedFramesPerSecond = 30.0;
  // The RMS of a body component over the frames since the reset (deg or m).
  double MotionRms(PoseParameter q) const;
  double CovarianceScale() const;
  struct ChangeStatistic {
    double z2 = 0.0;  // the largest z^2 (0: the test does not run yet)
    PoseParameter component = PoseParameter::kPitch;
    int frames = 0;  // of the sum that gave it
  };
  ChangeStatistic ChangeTest() const;
  // The smallest change of each mount component (PoseParameter order, deg or m) that the change
  // test sees within options.detect_seconds at `threshold`: sqrt(threshold) times the sigma of the
  // step of the longest sum it can take (the window's newest frames), scaled to
  // options.detect_seconds as 1 / sqrt(time); false while it cannot say (no sum's covariance yet).
  bool DetectableChange(double threshold, std::array<double, 5>* change) const;
  GroundPose MountEstimate() const;
};

void OnlineCalibrator::State::Reset() {
  window.clear();
  p = std::make_unique<RefineProblem>(header, options.refine);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.enable_fast_removal = true;
  p->problem = std::make_unique<ceres::Problem>(problem_options);
  p->sigma_px = sigma_px;
  p->sigma_vp = sigma_vp;
  p->loss = problems::MakeLoss(options.refine.loss, options.refine.loss_scale / sigma_px);
  const CameraIntrinsics& c = header.camera;
  p->intrinsics[0] = c.fx;
  p->intrinsics[1] = c.fy;
  p->intrinsics[2] = c.cx;
  p->intrinsics[3] = c.cy;
  p->problem->AddParameterBlock(p->intrinsics, 4);
  p->problem->SetParameterBlockConstant(p->intrinsics);
  // One constant shift block per line group of each set (seeding.cc's layout): the offsets are
  // the dataset's, and their coupling with the mount says what their uncertainty does to it.
  p->set_shifts.clear();
  p->line_groups.clear();
  first_group.clear();
  group_sigma.clear();
  for (const LineSet& set : header.line_sets) {
    p->line_groups.push_back(set.GroupOfLines());
    first_group.push_back(static_cast<int>(group_sigma.size()));
    p->set_shifts.emplace_back(set.GroupCount(), 0.0);
    group_sigma.insert(group_sigma.end(), set.GroupCount(), set.offset_sigma);
  }
  p->problem->AddParameterBlock(&p->zero_shift, 1);
  p->problem->SetParameterBlockConstant(&p->zero_shift);
  offset_coupling_marginalised = Eigen::MatrixXd::Zero(5, group_sigma.size());
  first_time.reset();
  last_time.reset();
  body_square_sum = {};
  // The gauge, as the batch's (AddMountBlock).
  body_manifold = problems::AddMountBlock(p.get(), &body_held);
  auto prior_cost = std::make_unique<MountPriorResidual>();
  prior = prior_cost.get();
  p->problem->AddResidualBlock(prior_cost.release(), nullptr, p->mount);
  prior_information.setZero();
  prior_mean.setZero();
  closed_form_sum = {};
  frames_used = 0;
  chi2_marginalised = 0.0;
  points_marginalised = 0;
  scores.clear();
  score_mean_cov.resize(0, 0);
  if (change_windows.empty()) {
    for (int k = options.change_frames; k < options.window; k *= 2) change_windows.push_back(k);
    score_sum_covs.assign(change_windows.size(), Eigen::MatrixXd());
  }
  change_pending.clear();
  prior_weight = {};
  prior_weight_sq = {};
  marginalised = 0;
  series_length = 0;
  recomputed_at = -1;
  covariance.setZero();
  change_run = 0;
}

void OnlineCalibrator::State::AddFrame(std::unique_ptr<WindowFrame> w) {
  using problems::BodyIndex;
  using problems::MountIndex;
  FrameState& f = w->state;
  f.frame = &w->frame;
  // Each line's shift block is its group's (as seeding.cc's AddViews), held at zero; a frame of
  // ground points has exact lines (zero_shift).
  f.lines.clear();
  for (const LineSetView& view : f.views) {
    std::vector<double*> blocks;
    for (size_t s = 0; s < header.line_sets.size(); ++s) {
      if (header.line_sets[s].name != view.name) continue;
      for (const LineObservation& obs : w->frame.lines) {
        if (obs.set == view.name) blocks.push_back(&p->set_shifts[s][p->line_groups[s][obs.index]]);
      }
    }
    if (blocks.size() != view.points.size()) blocks.assign(view.points.size(), &p->zero_shift);
    f.lines.push_back(blocks);
  }
  if (w->frame.time) {
    if (!first_time) first_time = w->frame.time;
    last_time = w->frame.time;
  }
  // The closed form seeds the mount (the first frame) and the held components' mean.
  for (const PoseParameter q : kAllPoseParameters) {
    const double v = Get(w->closed_form, q) * (IsAngle(q) ? kDegToRad : 1.0);
    closed_form_sum[MountIndex(q)] += v;
    if (frames_used == 0 || p->mount_held[MountIndex(q)]) {
      p->mount[MountIndex(q)] = closed_form_sum[MountIndex(q)] / (frames_used + 1);
    }
  }
  ++frames_used;
  // The body at the closed form's offset from the mount (to first order: the body's angles add
  // to the mount's, its heave to the height), so that the frame's first weights (a robust loss)
  // are those of its own pose: at rest, a frame whose body pitched 0.2 deg had good points
  // down-weighted, and its height at arrival was twice the batch's error. The closed form was
  // seeded without the outliers (SeedFrames).
  for (const PoseParameter q : kAllPoseParameters) {
    const double v = Get(w->closed_form, q) * (IsAngle(q) ? kDegToRad : 1.0);
    f.body[BodyIndex(q)] = body_held[BodyIndex(q)] ? 0.0 : v - p->mount[MountIndex(q)];
  }
  p->problem->AddParameterBlock(f.body, 5, body_manifold);
  if (std::all_of(body_held.begin(), body_held.end(), [](bool h) { return h; })) {
    p->problem->SetParameterBlockConstant(f.body);
  }
  f.in_problem = true;
  const size_t first_line = p->reweighted.size();
  problems::AddObservations(p.get(), &f);
  for (const auto& blocks : f.lines) {
    for (double* b : blocks) p->problem->SetParameterBlockConstant(b);
  }
  const std::array<double, 5> weights = problems::BodyPriorWeights(options.refine);
  if (std::any_of(weights.begin(), weights.end(), [](double v) { return v != 0.0; })) {
    w->motion_prior =
        p->problem->AddResidualBlock(problems::MotionPrior::Create(weights), nullptr, f.body);
  }
  w->points = 0;
  for (size_t k = first_line; k < p->reweighted.size(); ++k) {
    w->points += p->reweighted[k].second->points();
  }
  // The body's blocks in the problem's own order (GetResidualBlocksForParameterBlock gives them
  // in the order of a hash of their addresses, and the sums over them moved in the 13th digit
  // from one run's memory layout to another's).
  std::vector<ceres::ResidualBlockId> all, mine;
  p->problem->GetResidualBlocksForParameterBlock(f.body, &mine);
  const std::unordered_set<ceres::ResidualBlockId> of_body(mine.begin(), mine.end());
  p->problem->GetResidualBlocks(&all);
  std::vector<ceres::ResidualBlockId> ids;
  for (ceres::ResidualBlockId id : all) {
    if (of_body.count(id) > 0) ids.push_back(id);
  }
  for (ceres::ResidualBlockId id : ids) {
    WindowFrame::Block b{id,
                         p->problem->GetCostFunctionForResidualBlock(id),
                         p->problem->GetLossFunctionForResidualBlock(id),
                         nullptr,
                         {}};
    p->problem->GetParameterBlocksForResidualBlock(id, &b.parameters);
    for (auto r = p->reweighted.begin() + first_line; r != p->reweighted.end(); ++r) {
      if (r->first == id) b.line = r->second;
    }
    if (b.line == nullptr && id != w->motion_prior) w->points += b.cost->num_residuals();
    w->blocks.push_back(std::move(b));
  }
  window.push_back(std::move(w));
}

double OnlineCalibrator::State::FrameInterval() const {
  return interval_count > 0 ? interval_sum / interval_count : 1.0 / kUntimedFramesPerSecond;
}

Vector5 OnlineCalibrator::State::ProcessNoise() const {
  Vector5 q = Vector5::Zero();
  const double dt = FrameInterval();
  for (const PoseParameter c : kAllPoseParameters) {
    const int k = problems::MountIndex(c);
    if (p->mount_held[k]) continue;
    if (options.process_noise) {
      q[k] = (*options.process_noise)[Index(c)] * (IsAngle(c) ? kDegToRad : 1.0);
      continue;
    }
    // The walk over `memory` seconds as large as the sigma that the information of that many
    // seconds of frames gives: q^2 memory = 1 / (memory / dt * mean information).
    double information = 0.0;
    for (const auto& w : window) information += w->information(k, k);
    information /= std::max<std::size_t>(1, window.size());
    if (information > 0.0) q[k] = std::sqrt(dt / information) / options.memory;
  }
  return q;
}

// The random walk over one frame's interval into the prior: its covariance grows by q^2 dt, and
// each marginalised frame's weight in it shrinks as the information does.
void OnlineCalibrator::State::ApplyProcessNoise() {
  const Vector5 q = ProcessNoise();
  if (!(q.maxCoeff() > 0.0)) return;
  Matrix5 covariance_prior, information;
  if (!InverseOnFree(prior_information, p->mount_held, &covariance_prior)) return;  // none yet
  covariance_prior.diagonal() += q.cwiseAbs2() * FrameInterval();
  if (!InverseOnFree(covariance_prior, p->mount_held, &information)) return;
  for (int k = 0; k < 5; ++k) {
    if (p->mount_held[k] || !(prior_information(k, k) > 0.0)) continue;
    const double shrink = std::clamp(information(k, k) / prior_information(k, k), 0.0, 1.0);
    prior_weight[k] *= shrink;
    prior_weight_sq[k] *= shrink * shrink;
  }
  prior_information = information;
  prior->Set(prior_information, prior_mean);
}

// The oldest frame into the prior: its information and gradient on the mount at the current
// solution (the last Evaluate), its body eliminated. Its cost near the solution m0 is
// const + s^T (m - m0) + (m - m0)^T S (m - m0) / 2, so the prior (L, mu) becomes
// L' = L + S, mu' = L'^-1 (L mu + S m0 - s) on the free components.
void OnlineCalibrator::State::Marginalise() {
  WindowFrame& w = *window.front();
  const Vector5 m0 = w.evaluated_at;  // where its information and score were taken
  ApplyProcessNoise();
  for (int k = 0; k < 5; ++k) {
    prior_weight[k] += 1.0;
    prior_weight_sq[k] += 1.0;
  }
  const Matrix5 information = prior_information + w.information;
  Matrix5 inverse;
  if (!InverseOnFree(information, p->mount_held, &inverse)) {
    LOG(WARNING) << "online calibration: frame " << w.frame.id
                 << " left the window without a usable prior on the mount (its information is "
                    "singular with the prior's); the prior is kept as it was";
  } else {
    prior_mean = inverse * (prior_information * prior_mean + w.information * m0 - w.score);
    for (int k = 0; k < 5; ++k) {
      if (p->mount_held[k]) prior_mean[k] = m0[k];
    }
    prior_information = information;
    prior->Set(prior_information, prior_mean);
  }
  if (w.offset_coupling.size() > 0) offset_coupling_marginalised += w.offset_coupling;
  for (int k = 0; k < 5; ++k) body_square_sum[k] += w.state.body[k] * w.state.body[k];
  ++marginalised;
  chi2_marginalised += w.chi2;
  points_marginalised += w.points;
  scores.push_back(w.score);
  while (static_cast<int>(scores.size()) > kOnlineScoreHistory) scores.pop_front();
  // Its blocks out of the problem and of the reweighted lines.
  std::unordered_set<ceres::ResidualBlockId> ids(w.state.pixel_residuals.begin(),
                                                 w.state.pixel_residuals.end());
  auto& r = p->reweighted;
  r.erase(std::remove_if(r.begin(), r.end(), [&](const auto& e) { return ids.count(e.first) > 0; }),
          r.end());
  p->problem->RemoveParameterBlock(w.state.body);
  window.pop_front();
}

bool OnlineCalibrator::State::Solve() {
  if (p->loss != nullptr) {
    // One reweighting per frame: the lines' weights at the current solution (SolveProblem's
    // iteratively reweighted least squares, spread over the frames).
    // A frame's weights change when it is linearised again (Due): between, its blocks are the
    // ones its linearisation was taken of.
    for (auto& w : window) {
      if (!Due(*w)) continue;
      for (WindowFrame::Block& b : w->blocks) {
        if (b.line != nullptr) b.line->SetWeights(b.parameters.data(), p->loss.get());
      }
    }
  }
  if (GaussNewtonStep()) return true;
  ++ceres_solves;
  CeresSolve();
  return false;
}

double OnlineCalibrator::State::FrameCost(const WindowFrame& w, double* chi2) const {
  double cost = 0.0, pixels = 0.0;
  Eigen::VectorXd r;
  for (const WindowFrame::Block& b : w.blocks) {
    r.resize(b.cost->num_residuals());
    if (!b.cost->Evaluate(b.parameters.data(), r.data(), nullptr)) {
      return std::numeric_limits<double>::infinity();
    }
    double scale;
    cost += BlockCost(b.loss, r, &scale);
    if (b.id != w.motion_prior) pixels += r.squaredNorm();
  }
  if (chi2 != nullptr) *chi2 = pixels;
  return cost;
}

double OnlineCalibrator::State::WindowCost() const {
  double cost = 0.0;
  for (const auto& w : window) cost += FrameCost(*w);
  const Eigen::Map<const Vector5> m(p->mount);
  cost += 0.5 * (m - prior_mean).dot(prior_information * (m - prior_mean));
  return std::isfinite(cost) ? cost : std::numeric_limits<double>::infinity();
}

// Gauss-Newton on the window, the bodies eliminated: with every frame's blocks at the current
// point (Evaluate), the mount steps by dm = -(L + sum S_i)^-1 (L (m - mu) + sum s_i) and each body
// by -H_bb^-1 (g_b + H_bm dm) (the refinement's Schur complement, as Ceres' DENSE_SCHUR solves
// it). The step is halved until the cost falls, three times at most. Ceres' own solve of the
// same problem costs 2.5 times as much per frame: its set-up and a second Jacobian at the new
// point (a frame's update in the window of 100: 1.6 ms against the Gauss-Newton step's ~0.6).
bool OnlineCalibrator::State::GaussNewtonStep() {
  if (window.size() < 2) return false;  // the first frame: Ceres from the closed form
  for (auto& w : window) {
    if (Due(*w)) {
      Evaluate(w.get());
    } else {
      Refresh(w.get());
    }
  }
  Eigen::Map<Vector5> m(p->mount);
  const Vector5 m0 = m;
  double cost0 = 0.5 * (m0 - prior_mean).dot(prior_information * (m0 - prior_mean));
  Matrix5 information = prior_information;
  Vector5 gradient = prior_information * (m0 - prior_mean);
  for (const auto& w : window) {
    cost0 += w->cost;
    information += w->information;
    gradient += w->score;
  }
  for (int k = 0; k < 5; ++k) {
    if (p->mount_held[k]) gradient[k] = 0.0;
  }
  Matrix5 inverse;
  if (!std::isfinite(cost0) || !InverseOnFree(information, p->mount_held, &inverse)) return false;
  const Vector5 dm = -inverse * gradient;
  std::vector<Vector5> b0(window.size()), db(window.size());
  for (size_t i = 0; i < window.size(); ++i) {
    const WindowFrame& w = *window[i];
    b0[i] = Eigen::Map<const Vector5>(w.state.body);
    db[i] = -w.body_inverse * (w.body_gradient + w.body_mount * dm);
  }
  double alpha = 1.0;
  for (int halving = 0; halving < 4; ++halving, alpha *= 0.5) {
    m = m0 + alpha * dm;
    for (size_t i = 0; i < window.size(); ++i) {
      Eigen::Map<Vector5>(window[i]->state.body) = b0[i] + alpha * db[i];
    }
    if (WindowCost() <= cost0) return true;
  }
  m = m0;
  for (size_t i = 0; i < window.size(); ++i) Eigen::Map<Vector5>(window[i]->state.body) = b0[i];
  return false;
}

void OnlineCalibrator::State::CeresSolve() {
  ceres::Solver::Options o = problems::SolverLimits(options.refine);
  o.linear_solver_type = ceres::DENSE_SCHUR;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (const auto& w : window) ordering->AddElementToGroup(w->state.body, 0);
  ordering->AddElementToGroup(p->mount, 1);
  ordering->AddElementToGroup(p->intrinsics, 1);
  ordering->AddElementToGroup(&p->zero_shift, 1);
  for (auto& shifts : p->set_shifts) {
    for (double& b : shifts) {
      if (p->problem->HasParameterBlock(&b)) ordering->AddElementToGroup(&b, 1);
    }
  }
  o.linear_solver_ordering = ordering;
  ceres::Solver::Summary summary;
  ceres::Solve(o, p->problem.get(), &summary);
  if (summary.termination_type == ceres::FAILURE ||
      !std::all_of(p->mount, p->mount + 5, [](double v) { return std::isfinite(v); })) {
    throw DegenerateError("online calibration: the window's solve failed: " + summary.message);
  }
}

// The frame's Gauss-Newton blocks at the current solution, its body eliminated.
void OnlineCalibrator::State::Evaluate(WindowFrame* w) const {
  Eigen::Matrix<double, 10, 10> h = Eigen::Matrix<double, 10, 10>::Zero();
  Eigen::Matrix<double, 10, 1> g = Eigen::Matrix<double, 10, 1>::Zero();
  const int groups = static_cast<int>(group_sigma.size());
  Eigen::MatrixXd h_offsets = Eigen::MatrixXd::Zero(10, groups);  // (mount, body) by offsets
  double chi2 = 0.0, frame_cost = 0.0;
  for (const WindowFrame::Block& block : w->blocks) {
    const ceres::ResidualBlockId id = block.id;
    const ceres::CostFunction* cost = block.cost;
    const std::vector<double*>& blocks = block.parameters;
    const int n = cost->num_residuals();
    Eigen::VectorXd r(n);
    Eigen::Matrix<double, Eigen::Dynamic, 5, Eigen::RowMajor> jm(n, 5), jb(n, 5);
    jm.setZero();
    jb.setZero();
    std::vector<double*> jacobians(blocks.size(), nullptr);
    int group = -1, shift_block = -1;
    for (size_t b = 0; b < blocks.size(); ++b) {
      if (blocks[b] == p->mount) jacobians[b] = jm.data();
      if (blocks[b] == w->state.body) jacobians[b] = jb.data();
      const int k = GroupOf(blocks[b]);
      if (k >= 0 && group_sigma[k] > 0.0) {
        group = k;
        shift_block = static_cast<int>(b);
      }
    }
    cost->Evaluate(blocks.data(), r.data(), jacobians.data());
    // By the line's shift: central differences of the residuals alone (plain doubles), 1e-4 of
    // the offsets' sigma, instead of jets of every block.
    Eigen::VectorXd js = Eigen::VectorXd::Zero(n);
    if (shift_block >= 0) {
      const double h = 1e-4 * group_sigma[group];
      std::vector<double*> moved = blocks;
      double shift = *blocks[shift_block];
      moved[shift_block] = &shift;
      Eigen::VectorXd plus(n), minus(n);
      shift = *blocks[shift_block] + h;
      cost->Evaluate(moved.data(), plus.data(), nullptr);
      shift = *blocks[shift_block] - h;
      cost->Evaluate(moved.data(), minus.data(), nullptr);
      js = (plus - minus) / (2.0 * h);
    }
    if (id != w->motion_prior) chi2 += r.squaredNorm();
    double scale;
    frame_cost += BlockCost(block.loss, r, &scale);
    Eigen::Matrix<double, Eigen::Dynamic, 10> j(n, 10);
    j << jm, jb;
    j *= scale;
    r *= scale;
    js *= scale;
    h += j.transpose() * j;
    g += j.transpose() * r;
    if (group >= 0) h_offsets.col(group) += j.transpose() * js;
  }
  for (int k = 0; k < 5; ++k) {
    if (p->mount_held[k]) {
      h.row(k).setZero();
      h.col(k).setZero();
      g[k] = 0.0;
      h_offsets.row(k).setZero();
    }
    if (body_held[k]) {
      h.row(5 + k).setZero();
      h.col(5 + k).setZero();
      g[5 + k] = 0.0;
      h_offsets.row(5 + k).setZero();
    }
  }
  w->hessian = h;
  w->gradient = g;
  w->linearised_at << Eigen::Map<const Vector5>(p->mount), Eigen::Map<const Vector5>(w->state.body);
  w->since_linearised = 0;
  w->cost = frame_cost;
  w->chi2 = chi2;
  w->body_offset = h_offsets.bottomRows(5);
  Reduce(w, g);
  w->offset_coupling =
      h_offsets.topRows(5) - w->body_mount.transpose() * w->body_inverse * w->body_offset;
}

void OnlineCalibrator::State::Reduce(WindowFrame* w, const Eigen::Matrix<double, 10, 1>& g) const {
  const Eigen::Matrix<double, 10, 10>& h = w->hessian;
  const Matrix5 hmm = h.topLeftCorner<5, 5>();
  const Matrix5 hbm = h.bottomLeftCorner<5, 5>();
  const Matrix5 hbb = h.bottomRightCorner<5, 5>();
  Matrix5 hbb_inverse;
  w->evaluated_at = Eigen::Map<const Vector5>(p->mount);
  if (!InverseOnFree(hbb, body_held, &hbb_inverse)) {
    // The frame's body is not observed (its lines cannot fix it): the frame says nothing of the
    // mount that its body could not imitate, so it gives no information (rather than its pixels'
    // as though its body were known).
    w->information.setZero();
    w->score.setZero();
    w->body_inverse.setZero();
    w->body_mount.setZero();
    w->body_gradient.setZero();
    LOG_EVERY_N(WARNING, 100) << "online calibration: frame " << w->frame.id
                              << ": its body motion is not observed by its lines; it gives the "
                                 "mount no information";
    return;
  }
  w->information = hmm - hbm.transpose() * hbb_inverse * hbm;
  w->score = g.head<5>() - hbm.transpose() * hbb_inverse * g.tail<5>();
  w->body_inverse = hbb_inverse;
  w->body_mount = hbm;
  w->body_gradient = g.tail<5>();
}

void OnlineCalibrator::State::Refresh(WindowFrame* w) const {
  Eigen::Matrix<double, 10, 1> x;
  x << Eigen::Map<const Vector5>(p->mount), Eigen::Map<const Vector5>(w->state.body);
  ++w->since_linearised;
  w->cost = FrameCost(*w, &w->chi2);
  Reduce(w, w->gradient + w->hessian * (x - w->linearised_at));
}

bool OnlineCalibrator::State::Due(const WindowFrame& w) {
  return w.age < kFreshFrames || w.since_linearised + 1 >= kRelinearisePeriod;
}

int OnlineCalibrator::State::GroupOf(const double* block) const {
  for (size_t s = 0; s < p->set_shifts.size(); ++s) {
    const std::vector<double>& shifts = p->set_shifts[s];
    if (!shifts.empty() && block >= shifts.data() && block < shifts.data() + shifts.size()) {
      return first_group[s] + static_cast<int>(block - shifts.data());
    }
  }
  return -1;
}

Eigen::MatrixXd OnlineCalibrator::State::MountByOffsets() const {
  Eigen::MatrixXd coupling = offset_coupling_marginalised;
  for (const auto& w : window) {
    if (w->offset_coupling.size() > 0) coupling += w->offset_coupling;
  }
  return -covariance * coupling;
}

double OnlineCalibrator::State::SigmaFloor(PoseParameter q) const {
  const double prior = problems::BodySigma(options.refine, q);
  if (!(prior > 0.0) || std::isinf(prior)) return 0.0;
  // The drive's length, one frame's interval included; frames without a time (an image folder)
  // are taken as kUntimedFramesPerSecond apart.
  // With a process noise, the part of it the prior still holds: the frames' weights' equivalent
  // count, (sum w)^2 / sum w^2.
  const int k = problems::MountIndex(q);
  const double weight = prior_weight[k] + window.size(),
               weight_sq = prior_weight_sq[k] + window.size();
  const double held =
      weight_sq > 0.0 ? std::min(1.0, weight * weight / weight_sq / frames_used) : 1.0;
  const double span = held * (first_time && last_time ? (*last_time - *first_time) * frames_used /
                                                            std::max(1, frames_used - 1)
                                                      : frames_used / kUntimedFramesPerSecond);
  const double tau = options.correlation_time;
  if (!(span > 2.0 * tau)) return prior;
  return MotionRms(q) * MeanSigmaFactor(tau, span);
}

double OnlineCalibrator::State::MotionRms(PoseParameter q) const {
  double sum = body_square_sum[problems::BodyIndex(q)];
  for (const auto& w : window) {
    const double b = w->state.body[problems::BodyIndex(q)];
    sum += b * b;
  }
  return std::sqrt(sum / std::max(1, frames_used)) * (IsAngle(q) ? kRadToDeg : 1.0);
}

void OnlineCalibrator::State::EvaluateWindow(bool all_fresh) {
  // After the Gauss-Newton step every frame's numbers are those of the point the step left (each
  // frame's score there is its gradient with the body optimally re-adjusted, to first order,
  // whether or not the body is at its optimum yet; each keeps the mount they were taken at, for
  // Marginalise). After Ceres' solve (the first frame, or a step that did not lower the cost),
  // every frame is linearised again.
  if (!all_fresh) {
    for (auto& w : window) Evaluate(w.get());
  }
  for (auto& w : window) ++w->age;
}

// The series of the frames' scores in time order: the marginalised frames' (as they left the
// window), then the window's (at the current solution).
std::vector<Eigen::VectorXd> OnlineCalibrator::State::ScoreSeries() const {
  std::vector<Eigen::VectorXd> series(scores.begin(), scores.end());
  for (const auto& w : window) series.push_back(w->score);
  return series;
}

// The score series' covariances, again when the series has grown by a twentieth since the last
// time (~L change_frames 25 multiplications for the sum's, up to ~L kOnlineMaxLag 25 for the
// mean's: a few ms once every ~100 frames at kOnlineScoreHistory; the amortised cost per frame
// does not grow with the series). The series includes the newest frames: the sum's covariance
// then holds a road's bump while the bump is being tested, which kept a class D road's bumps
// below the threshold (chi2 7.4), where a covariance older by a tenth of the series gave 10.9
// and a false re-calibration, and one without the newest frames fired on every bump; a remount's
// scores, tens of times the series' own, stand out all the same (it is reported within 0.75 s).
void OnlineCalibrator::State::UpdateScoreStatistics() {
  const int length = static_cast<int>(scores.size() + window.size());
  if (recomputed_at >= 0 && frames_used - recomputed_at < std::max(1, length / 20)) return;
  const std::vector<Eigen::VectorXd> series = ScoreSeries();
  score_mean_cov = problems::CovarianceOfMean(series, kOnlineMaxLag);
  const int newest = std::min(change_windows.empty() ? 0 : change_windows.back(), length);
  const std::vector<Eigen::VectorXd> older(series.begin(), series.end() - newest);
  for (size_t j = 0; j < change_windows.size(); ++j) {
    const int k = change_windows[j];
    if (static_cast<int>(older.size()) >= kChangeSums * k) {
      score_sum_covs[j] = problems::CovarianceOfSum(older, k);
    }
  }
  series_length = length;
  recomputed_at = frames_used;
}

double OnlineCalibrator::State::CovarianceScale() const {
  if (options.refine.pixel_sigma > 0.0) return 1.0;
  double chi2 = chi2_marginalised;
  long points = points_marginalised;
  for (const auto& w : window) {
    chi2 += w->chi2;
    points += w->points;
  }
  int free_body = 0, free_mount = 0;
  for (int k = 0; k < 5; ++k) {
    free_body += body_held[k] ? 0 : 1;
    free_mount += p->mount_held[k] ? 0 : 1;
  }
  const double dof = static_cast<double>(points) - free_body * frames_used - free_mount;
  return dof > 0.0 ? chi2 / dof : 1.0;
}

// The mount's covariance (mount block's order): the drive's own when every component is
// observed and the series is long enough (as the batch's DriveCovariance: C Var(sum of scores) C,
// the sum's variance n m CovarianceOfMean of the newest m scores), else the information's,
// scaled.
Matrix5 OnlineCalibrator::State::MountCovariance(double scale) const {
  const Eigen::MatrixXd a = MountByOffsets();
  const Matrix5 offsets =
      a *
      Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(group_sigma.data(), group_sigma.size())
                          .array()
                          .square())
          .asDiagonal() *
      a.transpose();
  return offsets + MountCovarianceOfData(scale);
}

Matrix5 OnlineCalibrator::State::MountCovarianceOfData(double scale) const {
  const bool any_held =
      std::any_of(p->mount_held.begin(), p->mount_held.end(), [](bool h) { return h; });
  if (!any_held && frames_used >= problems::kMinFramesForDriveVariance &&
      score_mean_cov.rows() == 5) {
    // The frames' scores weighted as the prior holds them (1 each without a process noise:
    // the variance of the sum of frames_used scores, n L CovarianceOfMean).
    Vector5 n;
    for (int k = 0; k < 5; ++k) n[k] = std::sqrt(prior_weight_sq[k] + window.size());
    return covariance * (n.asDiagonal() * (series_length * score_mean_cov) * n.asDiagonal()) *
           covariance;
  }
  return scale * covariance;
}

// The change test: the sum of the newest k scores for each k of change_windows against its
// covariance under a steady mount, z^2 per observed component; the largest. 0 where the series
// older than the longest sum is too short to say (four sums' worth).
OnlineCalibrator::State::ChangeStatistic OnlineCalibrator::State::ChangeTest() const {
  ChangeStatistic best;
  Vector5 sum = Vector5::Zero();
  Matrix5 information = Matrix5::Zero();
  int taken = 0;
  for (size_t j = 0; j < change_windows.size(); ++j) {
    const int k = change_windows[j];
    if (k > static_cast<int>(window.size())) break;
    for (; taken < k; ++taken) {
      sum += window[window.size() - 1 - taken]->score;
      information += window[window.size() - 1 - taken]->information;
    }
    const Eigen::MatrixXd& v = score_sum_covs[j];
    Matrix5 inverse;
    if (v.rows() != 5 || !InverseOnFree(information, p->mount_held, &inverse)) continue;
    // The step the newest k frames alone would take from the mount, and its covariance.
    const Vector5 step = -inverse * sum;
    const Matrix5 step_cov = inverse * Matrix5(v) * inverse.transpose();
    for (const PoseParameter q : kAllPoseParameters) {
      const int c = problems::MountIndex(q);
      if (p->mount_held[c] || !(step_cov(c, c) > 0.0)) continue;
      const double z2 = step[c] * step[c] / step_cov(c, c);
      if (z2 > best.z2) best = {z2, q, k};
    }
  }
  return best;
}

bool OnlineCalibrator::State::DetectableChange(double threshold,
                                               std::array<double, 5>* change) const {
  Matrix5 information = Matrix5::Zero();
  int taken = 0, longest = -1;
  Matrix5 step_cov;
  for (size_t j = 0; j < change_windows.size(); ++j) {
    const int k = change_windows[j];
    if (k > static_cast<int>(window.size())) break;
    for (; taken < k; ++taken) information += window[window.size() - 1 - taken]->information;
    Matrix5 inverse;
    if (score_sum_covs[j].rows() != 5 || !InverseOnFree(information, p->mount_held, &inverse)) {
      continue;
    }
    step_cov = inverse * Matrix5(score_sum_covs[j]) * inverse.transpose();
    longest = k;
  }
  const double seconds = longest * FrameInterval();
  for (const PoseParameter q : kAllPoseParameters) {
    const int c = problems::MountIndex(q);
    // Without a sum's covariance yet: the body's motion as an exponentially correlated one of
    // correlation_time (the sigma floor's model), once twice that is driven.
    const double prior = problems::BodySigma(options.refine, q);
    double sd = 0.0;
    if (longest >= 0) {
      sd = std::sqrt(std::max(step_cov(c, c), 0.0) * seconds / options.detect_seconds);
    } else if (frames_used * FrameInterval() > 2.0 * options.correlation_time && prior > 0.0 &&
               !std::isinf(prior)) {
      sd = MotionRms(q) * MeanSigmaFactor(options.correlation_time, options.detect_seconds) /
           (IsAngle(q) ? kRadToDeg : 1.0);
    } else {
      return false;
    }
    (*change)[Index(q)] =
        p->mount_held[c] ? 0.0 : std::sqrt(threshold) * sd * (IsAngle(q) ? kRadToDeg : 1.0);
  }
  return true;
}

// The threshold: change_threshold, or change_calibration times the 99th percentile of the drive's
// own z^2 where that is higher (once kMinChangeHistory values are known).
double OnlineCalibrator::State::ChangeThreshold() {
  if (threshold_age-- > 0 && change_threshold > 0.0) return change_threshold;
  threshold_age = kThresholdPeriod - 1;
  change_threshold = options.change_threshold;
  if (options.change_calibration > 0.0 && change_history.size() < kMinChangeHistory) {
    change_threshold *= kEarlyThresholdFactor;  // the drive's own statistics not known yet
  } else if (options.change_calibration > 0.0) {
    std::vector<double> values(change_history.begin(), change_history.end());
    const auto q = values.begin() + static_cast<long>(0.99 * (values.size() - 1));
    std::nth_element(values.begin(), q, values.end());
    change_threshold = std::max(change_threshold, options.change_calibration * *q);
  }
  return change_threshold;
}

void OnlineCalibrator::State::RecordChange(double z2) {
  change_pending.push_back(z2);
  const size_t lag = change_windows.empty() ? 0 : static_cast<size_t>(change_windows.back());
  while (change_pending.size() > lag) {
    change_history.push_back(change_pending.front());
    change_pending.pop_front();
  }
  while (static_cast<int>(change_history.size()) > kOnlineScoreHistory) change_history.pop_front();
}

GroundPose OnlineCalibrator::State::MountEstimate() const {
  GroundPose m;
  for (const PoseParameter q : kAllPoseParameters) {
    const double v = p->mount[problems::MountIndex(q)];
    Get(m, q) = IsAngle(q) ? v * kRadToDeg : v;
  }
  return m;
}

void OnlineCalibrator::State::Rewhiten() {
  rewhitened = true;
  std::vector<double> r;  // pixels
  long parameters = 0;
  for (const auto& w : window) {
    parameters += 5;
    for (const WindowFrame::Block& b : w->blocks) {
      if (b.id == w->motion_prior) continue;
      std::vector<double> values(b.line != nullptr ? b.line->points() : b.cost->num_residuals());
      if (b.line != nullptr) {
        b.line->RawResiduals(b.parameters.data(), values.data());
      } else {
        b.cost->Evaluate(b.parameters.data(), values.data(), nullptr);
      }
      for (double v : values) {
        if (std::isfinite(v)) r.push_back(std::abs(v) * sigma_px);
      }
    }
  }
  if (r.empty()) return;
  double sigma = 0.0;
  if (options.refine.loss == LossType::kTrivial) {
    for (double v : r) sigma += v * v;
    sigma = std::sqrt(sigma / std::max<double>(1.0, static_cast<double>(r.size()) - parameters));
  } else {
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    sigma = r[r.size() / 2] / 0.6745;
  }
  sigma = std::max(sigma, kMinWhiteningSigma);
  if (std::abs(sigma - sigma_px) <= 0.1 * sigma_px) return;
  VLOG(1) << "online calibration: whitening " << sigma_px << " px -> " << sigma << " px";
  // The window again, from its frames, with the new whitening (its frames are checked already).
  std::vector<Frame> frames;
  for (const auto& w : window) frames.push_back(w->frame);
  if (options.refine.vanishing_point_sigma == 0.0) sigma_vp = sigma;
  sigma_px = sigma;
  score_sum_covs.assign(change_windows.size(), Eigen::MatrixXd());  // of the old whitening
  Reset();
  for (const Frame& f : frames) Process(f, /*check=*/false);
}

void OnlineCalibrator::State::CheckSequence(const Frame& frame) {
  frame.Check(header, "frame " + frame.id, "frame");
  if (recent_ids.count(frame.id) > 0) {
    throw InputError("frame " + frame.id + ": the id of a frame already given (among the last " +
                     std::to_string(kRecentIds) + ")");
  }
  if (frame.time && newest_time && *frame.time < *newest_time) {
    throw InputError("frame " + frame.id + ": time " + Format(*frame.time, 10) +
                     " s is before the last frame's " + Format(*newest_time, 10) +
                     " s (times must not decrease)");
  }
  if (frame.time) newest_time = frame.time;
  recent_ids.insert(frame.id);
  recent_order.push_back(frame.id);
  if (recent_order.size() > kRecentIds) {
    recent_ids.erase(recent_order.front());
    recent_order.pop_front();
  }
}

OnlineEstimate OnlineCalibrator::State::Process(const Frame& frame, bool check) {
  OnlineEstimate e;
  e.id = frame.id;
  e.time = frame.time;
  bool usable = true;
  try {
    if (check) CheckSequence(frame);
  } catch (const InputError& error) {
    e.reason = error.what();
    usable = false;
  }
  if (usable && frame.rejected) {
    e.reason = "frame " + frame.id + ": rejected by frame selection: " + *frame.rejected;
    usable = false;
  }
  std::unique_ptr<WindowFrame> w;
  if (usable) {
    // The batch's seeding on this frame alone: its views, closed form, and reasons.
    seeding_dataset.frames.assign(1, frame);
    RefineProblem seeding(seeding_dataset, options.refine);
    problems::SeedFrames(nullptr, &seeding);
    FrameState& f = seeding.frames[0];
    if (!f.error.empty() || !f.seed || f.views.empty()) {
      e.reason = !f.error.empty() ? f.error : "frame " + frame.id + ": no line set to use";
    } else {
      if (sigma_px == 0.0) {
        problems::SetWhitening(&seeding);
        sigma_px = std::max(seeding.sigma_px, kMinWhiteningSigma);
        sigma_vp = options.refine.vanishing_point_sigma > 0.0 ? seeding.sigma_vp : sigma_px;
        Reset();
      }
      w = std::make_unique<WindowFrame>();
      w->frame = frame;
      w->state.views = std::move(f.views);
      w->state.seed = f.seed;
      w->state.closed_form = f.closed_form;
      w->state.warnings = f.warnings;
      w->closed_form = f.seed->Pose();
      e.warnings = f.warnings;
    }
  }
  if (w) {
    if (frame.time) {
      // A pause (a stream's gap, a recording stopped and started) is no frame interval: once a
      // few are known, one over kPauseIntervals times their mean is left out of it, so that the
      // random walk, the sigma floor and the detection time stay at the frames' own rate.
      const double dt = previous_time ? *frame.time - *previous_time : 0.0;
      if (dt > 0.0 && (interval_count < kMinIntervalsForPause ||
                       dt <= kPauseIntervals * interval_sum / interval_count)) {
        interval_sum += dt;
        ++interval_count;
      }
      previous_time = frame.time;
    }
    if (static_cast<int>(window.size()) >= options.window) Marginalise();
    AddFrame(std::move(w));
    try {
      EvaluateWindow(Solve());
      Matrix5 total = prior_information;
      for (const auto& x : window) total += x->information;
      if (!InverseOnFree(total, p->mount_held, &covariance)) covariance.setConstant(NAN);
      UpdateScoreStatistics();
      e.used = true;
      if (!rewhitened && frames_used == kRewhitenFrames && options.refine.pixel_sigma == 0.0) {
        Rewhiten();
      }
    } catch (const DegenerateError& error) {
      // Ceres could not solve the window with this frame in it: what the window held cannot be
      // trusted, so the calibration starts again from the next frame, and says why.
      e.reason = "frame " + frame.id + ": " + error.what() +
                 "; not used, and the calibration starts again from the next frame";
      LOG(WARNING) << e.reason;
      Reset();
      state =
          state == TrackState::kCalibrating ? TrackState::kCalibrating : TrackState::kRecalibrating;
      run = 0;
      reset_reason = e.reason;
    }
  }
  if (p == nullptr || window.empty()) {
    e.state = state;
    e.state_reason = "no frame used yet";
    return e;
  }
  // The mount and its sigma.
  const double scale = CovarianceScale();
  const Matrix5 mount_cov = MountCovariance(scale);
  Matrix5 order = Matrix5::Zero();  // PoseParameter order from the mount block's
  std::array<bool, 5> held{};
  for (const PoseParameter q : kAllPoseParameters) {
    order(Index(q), problems::MountIndex(q)) = 1.0;
    held[Index(q)] = p->mount_held[problems::MountIndex(q)];
    if (held[Index(q)]) e.unobservable.push_back(q);
  }
  e.mount = MountEstimate();
  std::string warning;
  e.mount_sigma =
      problems::SigmaOf(order * mount_cov * order.transpose(), "mount sigma", &warning, held);
  if (!warning.empty()) e.warnings.push_back(warning);
  if (e.mount_sigma) {
    for (const PoseParameter q : kAllPoseParameters) {
      if (held[Index(q)]) continue;
      const double floor = SigmaFloor(q);  // deg or m, as the body's prior
      Get(*e.mount_sigma, q) = std::max(Get(*e.mount_sigma, q), floor);
    }
  }
  // This frame's pose and sigma: (mount, body) jointly, C_bm = -H_bb^-1 H_bm C, and the offsets'
  // share through both (d body / d offsets = -H_bb^-1 (H_bm A + H_bo)).
  if (e.used) {
    const WindowFrame& x = *window.back();
    const problems::MountPose model{header.camera_x};
    Eigen::Matrix3d r;
    Eigen::Vector3d t;
    model(p->mount, x.state.body, &r, &t);
    GroundFromCamera camera;
    camera.rotation = r;
    camera.translation = t;
    e.pose = camera.ToPose();
    // The mount's covariance as mount_sigma has it (the drive's own where it applies), without
    // the offsets' share, which is added through both blocks below.
    const Matrix5 c = MountCovarianceOfData(scale);
    const Matrix5 cbm = -x.body_inverse * x.body_mount * c;
    Eigen::Matrix<double, 10, 10> joint;
    joint << c, cbm.transpose(), cbm,
        scale * x.body_inverse - cbm * x.body_mount.transpose() * x.body_inverse;
    if (x.body_offset.size() > 0) {
      const Eigen::MatrixXd a = MountByOffsets();
      Eigen::MatrixXd d(10, a.cols());
      d << a, -x.body_inverse * (x.body_mount * a + x.body_offset);
      const Eigen::VectorXd var =
          Eigen::Map<const Eigen::VectorXd>(group_sigma.data(), group_sigma.size())
              .array()
              .square();
      joint += d * var.asDiagonal() * d.transpose();
    }
    const Eigen::Matrix<double, 5, 10> jac =
        problems::MountPoseJacobian(model, p->mount, x.state.body);
    std::string frame_warning;
    e.sigma = problems::SigmaOf(jac * joint * jac.transpose(), "sigma", &frame_warning);
    if (!frame_warning.empty()) e.warnings.push_back(frame_warning);
  }
  e.frames_used = frames_used;
  return e;
}

OnlineCalibrator::OnlineCalibrator(const Dataset& header, const OnlineOptions& options)
    : state_(std::make_unique<State>(header, options)) {
  options.Check();
  state_->header.frames.clear();
  state_->seeding_dataset.frames.clear();
  state_->header.CheckHeader();
}

OnlineCalibrator::~OnlineCalibrator() {
  VLOG(1) << "online calibration: " << state_->ceres_solves
          << " frames solved by Ceres (the first, and where the Gauss-Newton step did not lower "
             "the cost)";
}

namespace {

// Progress towards valid (0-100) and what is missing, from the frames used and the mount's sigma.
double Progress(const OnlineOptions& o, const OnlineEstimate& e, std::string* missing) {
  double progress = std::min(1.0, static_cast<double>(e.frames_used) / o.min_frames);
  std::string why;
  if (e.frames_used < o.min_frames) {
    why = std::to_string(e.frames_used) + " of " + std::to_string(o.min_frames) + " frames";
  }
  if (!e.mount_sigma) {
    why += std::string(why.empty() ? "" : "; ") + "the mount's sigma not available yet";
    progress = 0.0;
  } else {
    for (const PoseParameter q : kAllPoseParameters) {
      if (std::find(e.unobservable.begin(), e.unobservable.end(), q) != e.unobservable.end()) {
        continue;
      }
      const double sigma = Get(*e.mount_sigma, q), target = o.target_sigma[Index(q)];
      if (sigma <= target) continue;
      progress = std::min(progress, (target / sigma) * (target / sigma));
      why += std::string(why.empty() ? "" : "; ") + PoseParameterName(q) + " sigma " +
             Format(sigma) + " " + PoseParameterUnit(q) + " (needs <= " + Format(target) + ")";
    }
  }
  *missing = why;
  return 100.0 * progress;
}

// The first limit the mount breaks, in words; "" when none.
std::string BrokenLimit(const OnlineOptions& o, const GroundPose& mount) {
  for (const MountLimit& limit : o.limits) {
    const double v = Get(mount, limit.parameter);
    if (v >= limit.min && v <= limit.max) continue;
    return std::string("mount ") + PoseParameterName(limit.parameter) + " " + Format(v, 5) + " " +
           PoseParameterUnit(limit.parameter) + " outside the limits [" + Format(limit.min) + ", " +
           Format(limit.max) + "]";
  }
  return "";
}

}  // namespace

OnlineEstimate OnlineCalibrator::Update(const Frame& frame) {
  const auto start = std::chrono::steady_clock::now();
  State& s = *state_;
  const OnlineOptions& o = s.options;
  OnlineEstimate e = s.Process(frame);
  if (e.mount) {
    std::string missing;
    const double progress = Progress(o, e, &missing);
    // valid also needs that a change of 3 target sigma would be seen within options.detect_seconds.
    const auto unseen = [&s, &o](const OnlineEstimate& x) {
      std::array<double, 5> change{};
      if (!(o.detect_seconds > 0.0) || !x.mount_sigma ||
          !s.DetectableChange(s.ChangeThreshold(), &change)) {
        return std::string();
      }
      std::string why;
      for (const PoseParameter q : kAllPoseParameters) {
        if (std::find(x.unobservable.begin(), x.unobservable.end(), q) != x.unobservable.end()) {
          continue;
        }
        if (change[Index(q)] <= 3.0 * o.target_sigma[Index(q)]) continue;
        why += std::string(why.empty() ? "" : "; ") + "a change of " + PoseParameterName(q) +
               " below " + Format(change[Index(q)]) + " " + PoseParameterUnit(q) +
               " would not be seen within " + Format(o.detect_seconds) +
               " s at this body motion (needs <= 3 times its target sigma)";
      }
      return why;
    };
    if (missing.empty()) missing = unseen(e);
    const std::string broken = BrokenLimit(o, *e.mount);
    switch (s.state) {
      case TrackState::kCalibrating:
      case TrackState::kRecalibrating:
        if (!e.used) break;
        s.run = missing.empty() ? s.run + 1 : 0;
        if (s.run >= o.confirm_frames) {
          s.state = broken.empty() ? TrackState::kValid : TrackState::kInvalid;
          s.run = 0;
          s.reset_reason.clear();
        }
        break;
      case TrackState::kValid:
      case TrackState::kInvalid: {
        if (!e.used) break;
        const State::ChangeStatistic change = s.ChangeTest();
        const double threshold = s.ChangeThreshold();
        e.change_chi2 = change.z2;
        s.RecordChange(change.z2);
        s.change_run = change.z2 > threshold ? s.change_run + 1 : 0;
        if (s.change_run >= o.change_confirm) {
          // The camera moved on the vehicle: start again from this frame.
          s.reset_reason = "the newest " + std::to_string(change.frames) +
                           " frames contradict the mount (their " +
                           PoseParameterName(change.component) + " z^2 " + Format(change.z2) +
                           " > " + Format(threshold) + ", for " + std::to_string(o.change_confirm) +
                           " frames): the camera was knocked or remounted; recalibrating from "
                           "frame " +
                           frame.id;
          const double chi2 = e.change_chi2;
          s.Reset();  // the whitening stays: the camera and its noise are the same
          s.state = TrackState::kRecalibrating;
          s.run = 0;
          // This frame again, as the first of the new mount (checked already).
          e = s.Process(frame, /*check=*/false);
          e.change_chi2 = chi2;
          break;
        }
        // A mount whose change the test could not see in time is not valid any more (the body's
        // motion grew): calibrating, until it could again.
        const std::string cannot_see = unseen(e);
        s.unseen_run = cannot_see.empty() ? 0 : s.unseen_run + 1;
        if (s.unseen_run >= o.confirm_frames) {
          s.state = TrackState::kCalibrating;
          s.run = 0;
          s.unseen_run = 0;
          s.reset_reason.clear();
          break;
        }
        const bool outside = !broken.empty();
        const bool wrong = (s.state == TrackState::kValid) == outside;
        s.run = wrong ? s.run + 1 : 0;
        if (s.run >= o.confirm_frames) {
          s.state = outside ? TrackState::kInvalid : TrackState::kValid;
          s.run = 0;
        }
        break;
      }
    }
    e.state = s.state;
    std::string again_missing;
    const double p = e.mount ? Progress(o, e, &again_missing) : progress;
    if (e.mount && again_missing.empty() && s.state != TrackState::kValid &&
        s.state != TrackState::kInvalid) {
      again_missing = unseen(e);
    }
    if (s.state == TrackState::kValid || s.state == TrackState::kInvalid) {
      e.progress = 100.0;
      e.state_reason = s.state == TrackState::kInvalid ? BrokenLimit(o, *e.mount)
                                                       : "the mount's sigma within its targets";
      if (s.state == TrackState::kInvalid && e.state_reason.empty()) {
        e.state_reason = "back within the limits, for " + std::to_string(s.run) + " of " +
                         std::to_string(o.confirm_frames) + " frames";
      }
      const std::string now_broken = BrokenLimit(o, *e.mount);
      if (s.state == TrackState::kValid && !now_broken.empty()) {
        e.state_reason += "; " + now_broken + ", for " + std::to_string(s.run) + " of " +
                          std::to_string(o.confirm_frames) + " frames";
      }
    } else {
      e.progress = std::min(99.0, p);  // 100 is valid's
      e.state_reason = again_missing.empty()
                           ? "the targets met for " + std::to_string(s.run) + " of " +
                                 std::to_string(o.confirm_frames) + " frames in a row"
                           : "needs " + again_missing;
      if (!s.reset_reason.empty()) e.state_reason = s.reset_reason + "; " + e.state_reason;
    }
  } else {
    e.state = s.state;
  }
  e.latency_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return e;
}

}  // namespace groundcal
