// The refinement: seeds from the closed form, builds the ceres::Problem (like BuildProblem() in
// Ceres' bundle adjuster), solves it, and reads the covariance.
#include "groundcal/refine.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <glog/logging.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>

#include "groundcal/closed_form.h"
#include "groundcal/error.h"
#include "groundcal/projection.h"
#include "line_residuals.h"
#include "point_residuals.h"
#include "pose_models.h"
#include "prior_residuals.h"

namespace groundcal {
namespace {

using problems::BodyTemporalResidual;
using problems::GroundPointResidual;
using problems::LinePointResidual;
using problems::LinePointsResidual;
using problems::LineSpacingPrior;
using problems::MotionPrior;
using problems::MountPose;
using problems::PerFramePose;
using problems::PoseTemporalResidual;
using problems::SlopeResidual;
using problems::VanishingPointResidual;

// Everything the problem holds for one frame. Its parameter blocks live here, at stable
// addresses: the vector of frames is sized once, before any block is added.
struct FrameState {
  const Frame* frame = nullptr;
  std::vector<LineSetView> views;           // ideal pixels
  std::vector<std::vector<double*>> lines;  // offset block of each line of each view
  // per_frame, a frame of ground points alone (situation e): the points, pixels undistorted.
  // They are refined as points, not as the lines they lie on, so that they observe X as well.
  std::vector<GroundPointObservation> points;
  std::optional<ClosedFormSolution> closed_form;  // the frame's closed form
  std::optional<ClosedFormSolution> seed;  // what starts the refinement: the closed form or the
                                           // given initial pose
  std::string error;                       // why the frame is not refined
  bool two_directions = false;             // line sets in two directions
  bool x_observed = false;                 // X observable: two directions, or ground points
  bool in_problem = false;
  double quaternion[4] = {1, 0, 0, 0};                  // per_frame: R_gc (w, x, y, z)
  double centre[3] = {0, 0, 0};                         // per_frame: optical centre in G
  double body[5] = {0, 0, 0, 0, 0};                     // mount: body motion
  std::vector<ceres::ResidualBlockId> pixel_residuals;  // point-to-line blocks (1 or n points)
};

bool SpansTwoDirections(const std::vector<LineSetView>& views) {
  for (size_t i = 0; i < views.size(); ++i) {
    for (size_t j = i + 1; j < views.size(); ++j) {
      const double d = (views[i].direction_deg - views[j].direction_deg) * kDegToRad;
      if (std::abs(std::sin(d)) > 0.1) return true;
    }
  }
  return false;
}

ceres::LinearSolverType CeresSolver(LinearSolver s) {
  switch (s) {
    case LinearSolver::kDenseSchur:
      return ceres::DENSE_SCHUR;
    case LinearSolver::kSparseSchur:
      return ceres::SPARSE_SCHUR;
    case LinearSolver::kIterativeSchur:
      return ceres::ITERATIVE_SCHUR;
    case LinearSolver::kSparseNormalCholesky:
      return ceres::SPARSE_NORMAL_CHOLESKY;
    case LinearSolver::kDenseQr:
      return ceres::DENSE_QR;
    case LinearSolver::kAuto:
      break;
  }
  return ceres::SPARSE_NORMAL_CHOLESKY;
}

std::unique_ptr<ceres::LossFunction> MakeLoss(LossType type, double scale) {
  switch (type) {
    case LossType::kTrivial:
      return nullptr;
    case LossType::kHuber:
      return std::make_unique<ceres::HuberLoss>(scale);
    case LossType::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(scale);
    case LossType::kSoftL1:
      return std::make_unique<ceres::SoftLOneLoss>(scale);
  }
  return nullptr;
}

// Quaternion (w, x, y, z) of a rotation matrix, and back.
void ToQuaternion(const Eigen::Matrix3d& r, double* q) {
  const Eigen::Quaterniond e(r);
  q[0] = e.w();
  q[1] = e.x();
  q[2] = e.y();
  q[3] = e.z();
}

// The five pose numbers (radians, m) and X of a rotation and centre.
Eigen::Matrix<double, 6, 1> PoseNumbers(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  const Eigen::Vector3d ypr = YawPitchRollFromRotation(r);
  Eigen::Matrix<double, 6, 1> v;
  v << ypr, t.z(), t.y(), t.x();
  return v;
}

GroundPose ToGroundPose(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, bool with_x) {
  GroundFromCamera g;
  g.rotation = r;
  g.translation = t;
  return g.ToPose(with_x);
}

// 1-sigma of the five pose numbers (deg, m) from a covariance of the numbers in radians / m.
GroundPose SigmaOf(const Eigen::Matrix<double, 5, 5>& cov) {
  GroundPose s;
  const auto sd = [&](int i) { return std::sqrt(std::max(cov(i, i), 0.0)); };
  s.yaw = sd(0) * kRadToDeg;
  s.pitch = sd(1) * kRadToDeg;
  s.roll = sd(2) * kRadToDeg;
  s.height = sd(3);
  s.lateral = sd(4);
  return s;
}

class Refinement {
 public:
  Refinement(const Dataset& dataset, const RefineOptions& options,
             const std::vector<std::optional<GroundPose>>* initial)
      : dataset_(dataset), options_(options), initial_(initial) {}

  Result Run(const std::string& name);

 private:
  void SeedFrames();
  void AddParameterBlocks();
  void AddObservations(FrameState& f);
  void AddPriors();
  void Solve();
  void EstimateNoise();
  double SeedPixelSigma() const;
  // A frame's point-to-line residuals in pixels (without the loss).
  std::vector<double> PixelResiduals(const FrameState& f) const;
  void ComputeCovariance();
  bool SchurCovariance(std::vector<Eigen::MatrixXd>* frame_joint, Eigen::MatrixXd* mount_cov);
  Eigen::MatrixXd AmbientFromTangent(double* block, int size) const;
  Result MakeResult(const std::string& name) const;

  // Pose blocks of a frame, for the residuals.
  double* BlockA(FrameState& f) { return per_frame() ? f.quaternion : mount_; }
  double* BlockB(FrameState& f) { return per_frame() ? f.centre : f.body; }
  bool per_frame() const { return options_.model == RefineModel::kPerFrame; }
  std::pair<Eigen::Matrix3d, Eigen::Vector3d> CameraPose(const FrameState& f) const;

  template <typename Model>
  void AddObservationsWith(const Model& model, FrameState& f);
  template <typename Model>
  void AddPointObservationsWith(const Model& model, FrameState& f);

  const Dataset& dataset_;
  const RefineOptions& options_;
  const std::vector<std::optional<GroundPose>>* initial_;
  std::vector<FrameState> frames_;
  std::vector<std::vector<double>> set_offsets_;  // per dataset line set
  std::deque<double> fixed_offsets_;              // lines of ground points (situation e)
  double intrinsics_[4] = {0, 0, 0, 0};
  double mount_[5] = {0, 0, 0, 0, 0};
  std::array<bool, 5> mount_held_{};  // gauge
  double sigma_px_ = 1.0;             // whitening of the pixel residuals
  double sigma_vp_ = 1.0;
  double covariance_scale_ = 1.0;  // (a-posteriori sigma / sigma_px)^2
  double a_posteriori_sigma_ = 0.0;
  std::unique_ptr<ceres::LossFunction> loss_;
  std::vector<std::unique_ptr<ceres::Manifold>> manifolds_;
  std::unique_ptr<ceres::Problem> problem_;
  ceres::Solver::Summary summary_;
  bool covariance_ok_ = false;
  std::string covariance_error_;
  std::vector<std::optional<GroundPose>> frame_sigma_;
  std::optional<GroundPose> mount_sigma_;
};

std::pair<Eigen::Matrix3d, Eigen::Vector3d> Refinement::CameraPose(const FrameState& f) const {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  if (per_frame()) {
    PerFramePose()(f.quaternion, f.centre, &r, &t);
  } else {
    MountPose{dataset_.camera_x}(mount_, f.body, &r, &t);
  }
  return {r, t};
}

void Refinement::SeedFrames() {
  frames_.resize(dataset_.frames.size());
  set_offsets_.clear();
  for (const LineSet& set : dataset_.line_sets) set_offsets_.push_back(set.offsets);
  for (size_t i = 0; i < frames_.size(); ++i) {
    FrameState& f = frames_[i];
    f.frame = &dataset_.frames[i];
    f.views = FrameLineSetViews(dataset_, *f.frame);
    for (const LineSetView& view : f.views) {
      // Which dataset set is this view?
      size_t s = 0;
      while (dataset_.line_sets[s].name != view.name) ++s;
      std::vector<double*> blocks;
      for (const LineObservation& obs : f.frame->lines) {
        if (obs.set == view.name) blocks.push_back(&set_offsets_[s][obs.index]);
      }
      f.lines.push_back(blocks);
    }
    if (f.views.empty() && f.frame->ground_points.size() >= 6 && per_frame()) {
      f.points = f.frame->ground_points;
      std::vector<Eigen::Vector2d> raw;
      for (const GroundPointObservation& g : f.points) raw.push_back(g.pixel);
      const std::vector<Eigen::Vector2d> ideal = UndistortPixels(dataset_.camera, raw);
      for (size_t k = 0; k < ideal.size(); ++k) f.points[k].pixel = ideal[k];
    } else if (f.views.empty() && f.frame->ground_points.size() >= 6) {
      try {
        LineSetView view = GroundPointLineView(dataset_, *f.frame);
        std::vector<double*> blocks;
        for (double offset : view.offsets) {
          fixed_offsets_.push_back(offset);
          blocks.push_back(&fixed_offsets_.back());
        }
        f.views.push_back(std::move(view));
        f.lines.push_back(blocks);
      } catch (const DegenerateError&) {
        // Reported below through the closed form's error.
      }
    }
    f.two_directions = SpansTwoDirections(f.views);
    f.x_observed = f.two_directions || !f.points.empty();
    try {
      // With a robust loss the data may hold gross outliers: keep them out of the seed.
      ClosedFormOptions closed_form;
      closed_form.reject_outliers = options_.loss != LossType::kTrivial;
      closed_form.outlier_threshold = 3.0 * options_.loss_scale;
      f.closed_form = SolveFrame(dataset_, *f.frame, closed_form);
      f.seed = f.closed_form;
    } catch (const DegenerateError& e) {
      f.error = e.what();
    }
    if (initial_ != nullptr && (*initial_)[i]) {
      ClosedFormSolution given;
      given.pose = GroundFromCamera::FromPose(*(*initial_)[i], dataset_.camera_x);
      given.x_observed = (*initial_)[i]->x.has_value();
      f.seed = given;
    }
    // A given pose without X, for points that observe it: the closed form's X (situation e's
    // closed form aligns the points along X).
    if (f.seed && !f.points.empty() && !f.seed->x_observed && f.closed_form &&
        f.closed_form->x_observed) {
      f.seed->pose.translation.x() = f.closed_form->pose.translation.x();
      f.seed->x_observed = true;
    }
    if (f.views.empty() && f.points.empty()) {
      f.error = "frame " + f.frame->id + ": no line observations to refine";
    }
  }
}

void Refinement::AddParameterBlocks() {
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(problem_options);
  // The loss acts on whitened residuals: its scale in pixels becomes loss_scale / sigma.
  loss_ = MakeLoss(options_.loss, options_.loss_scale / sigma_px_);

  const CameraIntrinsics& c = dataset_.camera;
  intrinsics_[0] = c.fx;
  intrinsics_[1] = c.fy;
  intrinsics_[2] = c.cx;
  intrinsics_[3] = c.cy;

  // Which frames go in, and their seeds.
  const bool temporal = std::any_of(options_.temporal_sigma.begin(), options_.temporal_sigma.end(),
                                    [](double s) { return s > 0.0; });
  std::vector<int> seeded;
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (frames_[i].seed) seeded.push_back(static_cast<int>(i));
  }
  if (seeded.empty()) {
    throw DegenerateError(
        "no frame can be solved in closed form, so nothing seeds the "
        "refinement; first frame: " +
        (frames_.empty() ? std::string("none") : frames_.front().error));
  }
  if (per_frame()) {
    for (size_t i = 0; i < frames_.size(); ++i) {
      FrameState& f = frames_[i];
      if (f.views.empty() && f.points.empty()) continue;
      const ClosedFormSolution* seed = f.seed ? &*f.seed : nullptr;
      if (seed == nullptr && temporal) {
        // The nearest frame that the closed form solved.
        int best = seeded.front();
        for (int s : seeded) {
          if (std::abs(s - static_cast<int>(i)) < std::abs(best - static_cast<int>(i))) best = s;
        }
        seed = &*frames_[best].seed;
      }
      if (seed == nullptr) {
        f.error +=
            "; not refined: the closed form cannot seed it (a temporal prior or the "
            "mount model would seed it from other frames)";
        continue;
      }
      ToQuaternion(seed->pose.rotation, f.quaternion);
      Eigen::Map<Eigen::Vector3d>(f.centre) = seed->pose.translation;
      if (!seed->x_observed || !f.x_observed) f.centre[0] = dataset_.camera_x;
      if (f.frame->lateral) f.centre[1] = *f.frame->lateral;
      manifolds_.push_back(std::make_unique<ceres::QuaternionManifold>());
      problem_->AddParameterBlock(f.quaternion, 4, manifolds_.back().get());
      std::vector<int> held;
      if (!f.x_observed) held.push_back(0);     // X is not observed
      if (f.frame->lateral) held.push_back(1);  // lateral is known
      problem_->AddParameterBlock(f.centre, 3);
      if (!held.empty()) {
        manifolds_.push_back(std::make_unique<ceres::SubsetManifold>(3, held));
        problem_->SetManifold(f.centre, manifolds_.back().get());
      }
      f.in_problem = true;
    }
  } else {
    // The mount's seed: the component-wise median of the seeds, which a few bad frames cannot
    // move. Every body starts at rest: the body moves little, so the mount is a better start
    // for a frame than its own closed form when that one is spoiled by outliers.
    std::array<std::vector<double>, 5> values;
    for (int s : seeded) {
      const GroundPose p = frames_[s].seed->Pose();
      const double v[5] = {p.yaw * kDegToRad, p.pitch * kDegToRad, p.roll * kDegToRad, p.lateral,
                           p.height};
      for (int k = 0; k < 5; ++k) values[k].push_back(v[k]);
    }
    for (int k = 0; k < 5; ++k) {
      std::vector<double>& v = values[k];
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      mount_[k] = v[v.size() / 2];
    }
    const double sigmas[5] = {options_.body_pitch_sigma, options_.body_roll_sigma,
                              options_.body_heave_sigma, options_.heading_sigma,
                              options_.lateral_sigma};
    // Body component -> the mount component it duplicates.
    const int twin[5] = {problems::kMountPitch, problems::kMountRoll, problems::kMountHeight,
                         problems::kMountYaw, problems::kMountLateral};
    std::vector<int> body_held, mount_held;
    for (int k = 0; k < 5; ++k) {
      if (sigmas[k] == 0.0) body_held.push_back(k);
      if (std::isinf(sigmas[k])) {
        mount_held.push_back(twin[k]);
        mount_held_[twin[k]] = true;
      }
    }
    problem_->AddParameterBlock(mount_, 5);
    if (mount_held.size() == 5) {
      problem_->SetParameterBlockConstant(mount_);
    } else if (!mount_held.empty()) {
      manifolds_.push_back(std::make_unique<ceres::SubsetManifold>(5, mount_held));
      problem_->SetManifold(mount_, manifolds_.back().get());
    }
    ceres::Manifold* body_manifold = nullptr;
    if (!body_held.empty() && body_held.size() < 5) {
      manifolds_.push_back(std::make_unique<ceres::SubsetManifold>(5, body_held));
      body_manifold = manifolds_.back().get();
    }
    for (FrameState& f : frames_) {
      if (f.views.empty()) continue;
      for (int k : body_held) f.body[k] = 0.0;
      problem_->AddParameterBlock(f.body, 5, body_manifold);
      if (body_held.size() == 5) problem_->SetParameterBlockConstant(f.body);
      f.in_problem = true;
    }
  }

  // Shared blocks: offsets and intrinsics.
  for (FrameState& f : frames_) {
    if (!f.in_problem) continue;
    for (const auto& blocks : f.lines) {
      for (double* b : blocks) {
        if (!problem_->HasParameterBlock(b)) problem_->AddParameterBlock(b, 1);
      }
    }
  }
  for (size_t s = 0; s < set_offsets_.size(); ++s) {
    const double sigma = dataset_.line_sets[s].offset_sigma;
    for (size_t k = 0; k < set_offsets_[s].size(); ++k) {
      double* b = &set_offsets_[s][k];
      if (!problem_->HasParameterBlock(b)) continue;
      // Line 0 of each set is the gauge; offsets given as exact stay exact.
      if (!options_.estimate_offsets || sigma == 0.0 || k == 0) {
        problem_->SetParameterBlockConstant(b);
      }
    }
  }
  for (double& b : fixed_offsets_) {
    if (problem_->HasParameterBlock(&b)) problem_->SetParameterBlockConstant(&b);
  }
  problem_->AddParameterBlock(intrinsics_, 4);
  std::vector<int> held;
  const bool free[4] = {options_.free_fx, options_.free_fy, options_.free_cx, options_.free_cy};
  for (int k = 0; k < 4; ++k) {
    if (!free[k]) held.push_back(k);
  }
  if (held.size() == 4) {
    problem_->SetParameterBlockConstant(intrinsics_);
  } else if (!held.empty()) {
    manifolds_.push_back(std::make_unique<ceres::SubsetManifold>(4, held));
    problem_->SetManifold(intrinsics_, manifolds_.back().get());
  }
}

template <typename Model>
void Refinement::AddObservationsWith(const Model& model, FrameState& f) {
  for (size_t v = 0; v < f.views.size(); ++v) {
    const LineSetView& view = f.views[v];
    const Eigen::Vector3d u = GroundDirection(view.direction_deg);
    for (size_t k = 0; k < view.points.size(); ++k) {
      double* offset = f.lines[v][k];
      const bool slope = view.vanishing_point && view.points[k].size() == 1;
      if (!slope && !loss_) {
        // Plain least squares: one block for the whole line (the same sum of squares).
        f.pixel_residuals.push_back(problem_->AddResidualBlock(
            LinePointsResidual<Model>::Create(model, u, view.points[k], sigma_px_), nullptr,
            BlockA(f), BlockB(f), offset, intrinsics_));
        continue;
      }
      for (const Eigen::Vector2d& p : view.points[k]) {
        ceres::CostFunction* cost =
            slope ? SlopeResidual<Model>::Create(model, u, p, *view.vanishing_point, sigma_px_)
                  : LinePointResidual<Model>::Create(model, u, p, sigma_px_);
        f.pixel_residuals.push_back(problem_->AddResidualBlock(cost, loss_.get(), BlockA(f),
                                                               BlockB(f), offset, intrinsics_));
      }
    }
    if (view.vanishing_point) {
      problem_->AddResidualBlock(
          VanishingPointResidual<Model>::Create(model, u, *view.vanishing_point, sigma_vp_),
          loss_.get(), BlockA(f), BlockB(f), intrinsics_);
    }
  }
}

template <typename Model>
void Refinement::AddPointObservationsWith(const Model& model, FrameState& f) {
  for (const GroundPointObservation& g : f.points) {
    f.pixel_residuals.push_back(problem_->AddResidualBlock(
        GroundPointResidual<Model>::Create(model, g.ground, g.pixel, sigma_px_), loss_.get(),
        BlockA(f), BlockB(f), intrinsics_));
  }
}

void Refinement::AddObservations(FrameState& f) {
  if (per_frame()) {
    AddObservationsWith(PerFramePose(), f);
    AddPointObservationsWith(PerFramePose(), f);
  } else {
    AddObservationsWith(MountPose{dataset_.camera_x}, f);
  }
}

void Refinement::AddPriors() {
  // Line spacing.
  if (options_.estimate_offsets) {
    for (size_t s = 0; s < set_offsets_.size(); ++s) {
      const LineSet& set = dataset_.line_sets[s];
      if (set.offset_sigma == 0.0) continue;
      // Neighbours in the order of the offsets.
      std::vector<size_t> order(set.offsets.size());
      for (size_t k = 0; k < order.size(); ++k) order[k] = k;
      std::sort(order.begin(), order.end(),
                [&](size_t a, size_t b) { return set.offsets[a] < set.offsets[b]; });
      for (size_t k = 0; k + 1 < order.size(); ++k) {
        double* prev = &set_offsets_[s][order[k]];
        double* next = &set_offsets_[s][order[k + 1]];
        if (!problem_->HasParameterBlock(prev) || !problem_->HasParameterBlock(next)) continue;
        problem_->AddResidualBlock(
            LineSpacingPrior::Create(set.offsets[order[k + 1]] - set.offsets[order[k]],
                                     set.offset_sigma),
            nullptr, prev, next);
      }
    }
  }
  // Motion prior of the mount model.
  if (!per_frame()) {
    const double sigmas[5] = {options_.body_pitch_sigma * kDegToRad,
                              options_.body_roll_sigma * kDegToRad, options_.body_heave_sigma,
                              options_.heading_sigma * kDegToRad, options_.lateral_sigma};
    std::array<double, 5> w{};
    bool any = false;
    for (int k = 0; k < 5; ++k) {
      w[k] = (sigmas[k] > 0.0 && std::isfinite(sigmas[k])) ? 1.0 / sigmas[k] : 0.0;
      any = any || w[k] > 0.0;
    }
    if (any) {
      for (FrameState& f : frames_) {
        if (f.in_problem) problem_->AddResidualBlock(MotionPrior::Create(w), nullptr, f.body);
      }
    }
  }
  // Temporal smoothness between consecutive frames in the problem.
  std::array<double, 5> per_sqrt_s = options_.temporal_sigma;
  if (std::all_of(per_sqrt_s.begin(), per_sqrt_s.end(), [](double s) { return s == 0.0; })) {
    return;
  }
  for (int k = 0; k < 3; ++k) per_sqrt_s[k] *= kDegToRad;
  if (!per_frame()) {
    // Body order: pitch, roll, heave, heading, lateral.
    per_sqrt_s = {per_sqrt_s[1], per_sqrt_s[2], per_sqrt_s[3], per_sqrt_s[0], per_sqrt_s[4]};
  }
  FrameState* prev = nullptr;
  for (FrameState& f : frames_) {
    if (!f.in_problem) continue;
    if (prev != nullptr) {
      const double dt = std::max(*f.frame->time - *prev->frame->time, 1e-6);
      const std::array<double, 5> w = problems::RandomWalkWeights(per_sqrt_s, dt);
      if (per_frame()) {
        problem_->AddResidualBlock(PoseTemporalResidual::Create(w), nullptr, prev->quaternion,
                                   prev->centre, f.quaternion, f.centre);
      } else {
        problem_->AddResidualBlock(BodyTemporalResidual::Create(w), nullptr, prev->body, f.body);
      }
    }
    prev = &f;
  }
}

void Refinement::Solve() {
  ceres::Solver::Options o;
  o.max_num_iterations = options_.max_iterations;
  o.function_tolerance = options_.function_tolerance;
  o.gradient_tolerance = options_.gradient_tolerance;
  o.parameter_tolerance = options_.parameter_tolerance;
  o.num_threads = options_.threads;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  const bool temporal = std::any_of(options_.temporal_sigma.begin(), options_.temporal_sigma.end(),
                                    [](double s) { return s > 0.0; });
  if (options_.linear_solver == LinearSolver::kAuto) {
    // Frames share the mount (or freed intrinsics / offsets) and, without temporal priors, are
    // otherwise independent: eliminate them (Schur). Otherwise the sparse normal equations.
    const bool shared = !per_frame() || options_.free_fx || options_.free_fy || options_.free_cx ||
                        options_.free_cy || options_.estimate_offsets;
    o.linear_solver_type = shared && !temporal ? ceres::DENSE_SCHUR : ceres::SPARSE_NORMAL_CHOLESKY;
  } else {
    o.linear_solver_type = CeresSolver(options_.linear_solver);
  }
  if (o.linear_solver_type == ceres::DENSE_SCHUR || o.linear_solver_type == ceres::SPARSE_SCHUR ||
      o.linear_solver_type == ceres::ITERATIVE_SCHUR) {
    if (!per_frame() && !temporal) {
      // Eliminate the body blocks, keep the shared ones.
      auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
      for (FrameState& f : frames_) {
        if (f.in_problem) ordering->AddElementToGroup(f.body, 0);
      }
      ordering->AddElementToGroup(mount_, 1);
      ordering->AddElementToGroup(intrinsics_, 1);
      for (auto& offsets : set_offsets_) {
        for (double& b : offsets) {
          if (problem_->HasParameterBlock(&b)) ordering->AddElementToGroup(&b, 1);
        }
      }
      for (double& b : fixed_offsets_) {
        if (problem_->HasParameterBlock(&b)) ordering->AddElementToGroup(&b, 1);
      }
      o.linear_solver_ordering = ordering;
    }
  }
  std::string why;
  if (!o.IsValid(&why)) throw InputError("solver options: " + why);
  ceres::Solve(o, problem_.get(), &summary_);
  VLOG(1) << summary_.FullReport();
  if (VLOG_IS_ON(2)) {
    for (const auto& it : summary_.iterations)
      VLOG(2) << it.iteration << " " << it.cost << " " << it.step_norm << " "
              << it.trust_region_radius << " " << it.step_is_successful;
  }
  if (!summary_.IsSolutionUsable()) {
    throw DegenerateError("the refinement failed: " + summary_.message);
  }
}

std::vector<double> Refinement::PixelResiduals(const FrameState& f) const {
  std::vector<double> out;
  for (ceres::ResidualBlockId id : f.pixel_residuals) {
    const int n = problem_->GetCostFunctionForResidualBlock(id)->num_residuals();
    std::vector<double> values(n);
    problem_->EvaluateResidualBlock(id, /*apply_loss_function=*/false, nullptr, values.data(),
                                    nullptr);
    for (double v : values) out.push_back(v * sigma_px_);
  }
  return out;
}

// The pixel noise seen in the closed-form solutions: the RMS of the point-to-line distances, or
// with a robust loss their median absolute value / 0.6745 (outliers would inflate the RMS).
double Refinement::SeedPixelSigma() const {
  std::vector<double> r;
  for (const FrameState& f : frames_) {
    if (!f.closed_form) continue;
    for (const LineSetView& view : f.views) {
      const Eigen::Vector3d u = GroundDirection(view.direction_deg);
      for (size_t k = 0; k < view.points.size(); ++k) {
        const Eigen::Vector3d line =
            ImageOfGroundLine(dataset_.camera.K(), f.closed_form->pose, u, view.offsets[k]);
        for (const auto& p : view.points[k]) r.push_back(std::abs(SignedDistanceToLine(line, p)));
      }
    }
    for (const GroundPointObservation& g : f.points) {
      if (!f.seed) continue;
      const auto q = ProjectGroundPoint(dataset_.camera.K(), f.seed->pose, g.ground);
      if (!q) continue;
      r.push_back(std::abs(q->x() - g.pixel.x()));
      r.push_back(std::abs(q->y() - g.pixel.y()));
    }
  }
  if (r.empty()) return 1.0;
  double sigma = 0.0;
  if (options_.loss == LossType::kTrivial) {
    for (double v : r) sigma += v * v;
    sigma = std::sqrt(sigma / r.size());
  } else {
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    sigma = r[r.size() / 2] / 0.6745;
  }
  return std::max(sigma, 1e-6);
}

void Refinement::EstimateNoise() {
  // Pixel residuals in pixels.
  std::vector<double> r;
  for (const FrameState& f : frames_) {
    for (double v : PixelResiduals(f)) r.push_back(v);
  }
  if (r.empty()) return;
  double sigma = 0.0;
  if (options_.loss == LossType::kTrivial) {
    double sum = 0.0;
    for (double v : r) sum += v * v;
    const double dof = std::max<double>(
        1.0, static_cast<double>(r.size()) - summary_.num_effective_parameters_reduced);
    sigma = std::sqrt(sum / dof);
  } else {
    // Robust: the median absolute residual of a Gaussian is 0.6745 sigma.
    std::vector<double> a;
    for (double v : r) a.push_back(std::abs(v));
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    sigma = a[a.size() / 2] / 0.6745;
  }
  a_posteriori_sigma_ = sigma;
  if (options_.pixel_sigma == 0.0 && sigma_px_ > 0.0) {
    covariance_scale_ = (sigma / sigma_px_) * (sigma / sigma_px_);
  }
}

// The ambient-by-tangent Jacobian of a parameter block's manifold at its value (identity for
// a block without one): it maps a tangent-space covariance to the block's own numbers.
Eigen::MatrixXd Refinement::AmbientFromTangent(double* block, int size) const {
  const ceres::Manifold* manifold = problem_->GetManifold(block);
  if (manifold == nullptr) return Eigen::MatrixXd::Identity(size, size);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> j(manifold->AmbientSize(),
                                                                           manifold->TangentSize());
  manifold->PlusJacobian(block, j.data());
  return j;
}

// Covariance by the Schur complement, in time linear in the frames: the frames' blocks (the
// e-blocks) share residuals only with the shared blocks (the f-blocks: mount, freed
// intrinsics and offsets), never with each other, so with H = J^T J
//   S = H_ff - sum_i H_fe_i H_ee_i^-1 H_ef_i,   C_ff = S^-1,
//   C_ee_i = H_ee_i^-1 + H_ee_i^-1 H_ef_i C_ff H_fe_i H_ee_i^-1,   C_ef_i = -H_ee_i^-1 H_ef_i C_ff.
// Returns false when the problem does not have that shape (temporal priors chain the frames);
// sets covariance_error_ when a block is singular (not observable).
bool Refinement::SchurCovariance(std::vector<Eigen::MatrixXd>* frame_joint,
                                 Eigen::MatrixXd* mount_cov) {
  // Columns: the free shared blocks first, then each frame's free blocks.
  std::vector<double*> shared;
  std::vector<int> shared_size;
  const auto add_shared = [&](double* b, int size) {
    if (problem_->HasParameterBlock(b) && !problem_->IsParameterBlockConstant(b)) {
      shared.push_back(b);
      shared_size.push_back(size);
    }
  };
  if (!per_frame()) add_shared(mount_, 5);
  add_shared(intrinsics_, 4);
  for (auto& offsets : set_offsets_) {
    for (double& b : offsets) add_shared(&b, 1);
  }
  std::vector<double*> blocks = shared;
  std::vector<int> column_owner;  // -1: shared, else frame index
  std::vector<int> column_local;  // index within the shared columns or the frame's columns
  int shared_columns = 0;
  for (double* b : shared) {
    for (int k = 0; k < problem_->ParameterBlockTangentSize(b); ++k) {
      column_owner.push_back(-1);
      column_local.push_back(shared_columns++);
    }
  }
  std::vector<int> frame_columns(frames_.size(), 0);
  for (size_t i = 0; i < frames_.size(); ++i) {
    FrameState& f = frames_[i];
    if (!f.in_problem) continue;
    std::vector<double*> own =
        per_frame() ? std::vector<double*>{f.quaternion, f.centre} : std::vector<double*>{f.body};
    for (double* b : own) {
      if (problem_->IsParameterBlockConstant(b)) continue;
      blocks.push_back(b);
      for (int k = 0; k < problem_->ParameterBlockTangentSize(b); ++k) {
        column_owner.push_back(static_cast<int>(i));
        column_local.push_back(frame_columns[i]++);
      }
    }
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.apply_loss_function = true;
  eo.num_threads = options_.threads;
  ceres::CRSMatrix jacobian;
  if (!problem_->Evaluate(eo, nullptr, nullptr, nullptr, &jacobian)) return false;
  // Normal-equation blocks.
  const int F = shared_columns;
  Eigen::MatrixXd h_ff = Eigen::MatrixXd::Zero(F, F);
  std::vector<Eigen::MatrixXd> h_ee(frames_.size()), h_ef(frames_.size());
  for (size_t i = 0; i < frames_.size(); ++i) {
    h_ee[i] = Eigen::MatrixXd::Zero(frame_columns[i], frame_columns[i]);
    h_ef[i] = Eigen::MatrixXd::Zero(frame_columns[i], F);
  }
  for (int r = 0; r < jacobian.num_rows; ++r) {
    const int begin = jacobian.rows[r], end = jacobian.rows[r + 1];
    int frame = -1;
    for (int a = begin; a < end; ++a) {
      const int owner = column_owner[jacobian.cols[a]];
      if (owner < 0) continue;
      if (frame >= 0 && owner != frame) return false;  // a residual links two frames
      frame = owner;
    }
    for (int a = begin; a < end; ++a) {
      const int ca = jacobian.cols[a];
      const double va = jacobian.values[a];
      for (int b = begin; b < end; ++b) {
        const int cb = jacobian.cols[b];
        const double v = va * jacobian.values[b];
        const int oa = column_owner[ca], ob = column_owner[cb];
        if (oa < 0 && ob < 0) {
          h_ff(column_local[ca], column_local[cb]) += v;
        } else if (oa >= 0 && ob >= 0) {
          h_ee[oa](column_local[ca], column_local[cb]) += v;
        } else if (oa >= 0) {
          h_ef[oa](column_local[ca], column_local[cb]) += v;
        }
      }
    }
  }
  const auto singular = [this]() {
    covariance_error_ =
        "the covariance is not available: the normal equations are singular, so some parameter "
        "is not observable from these data";
    LOG(WARNING) << covariance_error_;
    return true;
  };
  // A symmetric block is invertible when, scaled to a unit diagonal by the diagonal of the
  // information it came from (`reference`), its smallest eigenvalue is clear of rounding: a
  // parameter that the others can imitate (intrinsics seen through one line set) leaves ~1e-12.
  const auto invert = [](const Eigen::MatrixXd& m, const Eigen::VectorXd& reference,
                         Eigen::MatrixXd* inverse) {
    const Eigen::VectorXd d = reference.cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd scaled = d.asDiagonal() * m * d.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
    if (!(eig.eigenvalues().minCoeff() > 1e-9)) return false;
    *inverse = d.asDiagonal() * eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
               eig.eigenvectors().transpose() * d.asDiagonal();
    return true;
  };
  std::vector<Eigen::MatrixXd> h_ee_inv(frames_.size());
  Eigen::MatrixXd schur = h_ff;
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (frame_columns[i] == 0) continue;
    if (!invert(h_ee[i], h_ee[i].diagonal(), &h_ee_inv[i])) return singular();
    schur -= h_ef[i].transpose() * h_ee_inv[i] * h_ef[i];
  }
  Eigen::MatrixXd c_ff = Eigen::MatrixXd::Zero(F, F);
  if (F > 0 && !invert(schur, h_ff.diagonal(), &c_ff)) return singular();
  // Back to each block's own numbers.
  Eigen::MatrixXd mount_from_tangent;
  int mount_offset = 0;
  if (!per_frame()) {
    mount_from_tangent = Eigen::MatrixXd::Zero(5, 0);
    if (!shared.empty() && shared.front() == mount_) {
      mount_from_tangent = AmbientFromTangent(mount_, 5);
    }
    const int m = static_cast<int>(mount_from_tangent.cols());
    *mount_cov = mount_from_tangent * c_ff.block(mount_offset, mount_offset, m, m) *
                 mount_from_tangent.transpose();
  }
  frame_joint->assign(frames_.size(), Eigen::MatrixXd());
  for (size_t i = 0; i < frames_.size(); ++i) {
    FrameState& f = frames_[i];
    if (!f.in_problem) continue;
    const Eigen::MatrixXd c_ee =
        h_ee_inv[i].size() > 0
            ? Eigen::MatrixXd(h_ee_inv[i] +
                              h_ee_inv[i] * h_ef[i] * c_ff * h_ef[i].transpose() * h_ee_inv[i])
            : Eigen::MatrixXd(0, 0);
    if (per_frame()) {
      // (rotation tangent 3, centre 3): the quaternion stays in its tangent space.
      Eigen::MatrixXd map = Eigen::MatrixXd::Zero(6, frame_columns[i]);
      map.topLeftCorner(3, 3).setIdentity();
      const Eigen::MatrixXd centre = AmbientFromTangent(f.centre, 3);
      map.bottomRightCorner(3, centre.cols()) = centre;
      (*frame_joint)[i] = map * c_ee * map.transpose();
    } else {
      const Eigen::MatrixXd body = AmbientFromTangent(f.body, 5);
      const int m = static_cast<int>(mount_from_tangent.cols());
      Eigen::MatrixXd joint = Eigen::MatrixXd::Zero(10, 10);
      joint.topLeftCorner(5, 5) = *mount_cov;
      if (body.cols() > 0) {
        joint.bottomRightCorner(5, 5) = body * c_ee * body.transpose();
        if (m > 0) {
          const Eigen::MatrixXd c_ef = -h_ee_inv[i] * h_ef[i] * c_ff;  // body x shared
          const Eigen::MatrixXd cross = mount_from_tangent *
                                        c_ef.block(0, mount_offset, c_ef.rows(), m).transpose() *
                                        body.transpose();
          joint.topRightCorner(5, 5) = cross;
          joint.bottomLeftCorner(5, 5) = cross.transpose();
        }
      }
      (*frame_joint)[i] = joint;
    }
  }
  covariance_ok_ = true;
  return true;
}

void Refinement::ComputeCovariance() {
  frame_sigma_.assign(frames_.size(), std::nullopt);
  if (!options_.covariance) return;
  // frame_joint: per_frame (rotation tangent 3, centre 3); mount (mount 5, body 5), each block
  // in its own numbers. mount_cov: the mount's 5 x 5.
  std::vector<Eigen::MatrixXd> frame_joint;
  Eigen::MatrixXd mount_cov;
  if (!SchurCovariance(&frame_joint, &mount_cov)) {
    // Frames chained by temporal priors: Ceres' covariance of the whole problem.
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;
    co.num_threads = options_.threads;
    co.apply_loss_function = true;
    ceres::Covariance covariance(co);
    std::vector<std::pair<const double*, const double*>> blocks;
    for (FrameState& f : frames_) {
      if (!f.in_problem) continue;
      if (per_frame()) {
        blocks.emplace_back(f.quaternion, f.quaternion);
        blocks.emplace_back(f.centre, f.centre);
      } else {
        blocks.emplace_back(mount_, f.body);
        blocks.emplace_back(f.body, f.body);
      }
    }
    if (!per_frame()) blocks.emplace_back(mount_, mount_);
    if (!covariance.Compute(blocks, problem_.get())) {
      covariance_error_ =
          "the covariance is not available: the Jacobian is rank deficient, so some parameter "
          "is not observable from these data";
      LOG(WARNING) << covariance_error_;
      return;
    }
    covariance_ok_ = true;
    frame_joint.assign(frames_.size(), Eigen::MatrixXd());
    Eigen::Matrix<double, 5, 5, Eigen::RowMajor> mm = Eigen::Matrix<double, 5, 5>::Zero();
    if (!per_frame()) {
      covariance.GetCovarianceBlock(mount_, mount_, mm.data());
      mount_cov = mm;
    }
    for (size_t i = 0; i < frames_.size(); ++i) {
      FrameState& f = frames_[i];
      if (!f.in_problem) continue;
      if (per_frame()) {
        // The rotation-centre cross terms do not enter any sigma: left at zero.
        Eigen::Matrix<double, 3, 3, Eigen::RowMajor> qq, tt;
        covariance.GetCovarianceBlockInTangentSpace(f.quaternion, f.quaternion, qq.data());
        covariance.GetCovarianceBlock(f.centre, f.centre, tt.data());
        Eigen::MatrixXd joint = Eigen::MatrixXd::Zero(6, 6);
        joint.topLeftCorner(3, 3) = qq;
        joint.bottomRightCorner(3, 3) = tt;
        frame_joint[i] = joint;
      } else {
        Eigen::Matrix<double, 5, 5, Eigen::RowMajor> mb, bb;
        covariance.GetCovarianceBlock(mount_, f.body, mb.data());
        covariance.GetCovarianceBlock(f.body, f.body, bb.data());
        Eigen::MatrixXd joint(10, 10);
        joint << Eigen::MatrixXd(mm), Eigen::MatrixXd(mb), Eigen::MatrixXd(mb).transpose(),
            Eigen::MatrixXd(bb);
        frame_joint[i] = joint;
      }
    }
  }
  if (!covariance_ok_) return;
  const double scale = covariance_scale_;
  const double eps = 1e-7;
  if (per_frame()) {
    const ceres::QuaternionManifold manifold;
    for (size_t i = 0; i < frames_.size(); ++i) {
      FrameState& f = frames_[i];
      if (!f.in_problem) continue;
      // Jacobian of (yaw, pitch, roll, height, lateral) by numeric differences.
      Eigen::Matrix<double, 5, 6> J = Eigen::Matrix<double, 5, 6>::Zero();
      for (int k = 0; k < 3; ++k) {
        double delta[3] = {0, 0, 0}, plus[4], minus[4];
        delta[k] = eps;
        manifold.Plus(f.quaternion, delta, plus);
        delta[k] = -eps;
        manifold.Plus(f.quaternion, delta, minus);
        const Eigen::Vector3d t = Eigen::Map<const Eigen::Vector3d>(f.centre);
        Eigen::Matrix3d rp, rm;
        Eigen::Vector3d unused;
        PerFramePose()(plus, f.centre, &rp, &unused);
        PerFramePose()(minus, f.centre, &rm, &unused);
        const Eigen::Matrix<double, 6, 1> d = PoseNumbers(rp, t) - PoseNumbers(rm, t);
        J.col(k) = d.head<5>() / (2 * eps);
      }
      J(3, 5) = 1.0;  // height = centre z
      J(4, 4) = 1.0;  // lateral = centre y
      const Eigen::Matrix<double, 5, 5> c = scale * J * frame_joint[i] * J.transpose();
      frame_sigma_[i] = SigmaOf(c);
      // X = centre x, where the frame observes it (held otherwise, with no variance).
      if (f.x_observed) frame_sigma_[i]->x = std::sqrt(std::max(0.0, scale * frame_joint[i](3, 3)));
    }
    return;
  }
  // Mount numbers are (yaw, pitch, roll, lateral, height); sigma wants height before lateral.
  Eigen::Matrix<double, 5, 5> p = Eigen::Matrix<double, 5, 5>::Zero();
  p(0, 0) = p(1, 1) = p(2, 2) = 1.0;
  p(3, 4) = p(4, 3) = 1.0;
  const Eigen::Matrix<double, 5, 5> mm = mount_cov;
  mount_sigma_ = SigmaOf(scale * p * mm * p.transpose());
  const MountPose model{dataset_.camera_x};
  for (size_t i = 0; i < frames_.size(); ++i) {
    FrameState& f = frames_[i];
    if (!f.in_problem) continue;
    Eigen::Matrix<double, 5, 10> J;
    for (int k = 0; k < 10; ++k) {
      double m_plus[5], m_minus[5], b_plus[5], b_minus[5];
      std::copy(mount_, mount_ + 5, m_plus);
      std::copy(mount_, mount_ + 5, m_minus);
      std::copy(f.body, f.body + 5, b_plus);
      std::copy(f.body, f.body + 5, b_minus);
      (k < 5 ? m_plus[k] : b_plus[k - 5]) += eps;
      (k < 5 ? m_minus[k] : b_minus[k - 5]) -= eps;
      Eigen::Matrix3d rp, rm;
      Eigen::Vector3d tp, tm;
      model(m_plus, b_plus, &rp, &tp);
      model(m_minus, b_minus, &rm, &tm);
      J.col(k) = (PoseNumbers(rp, tp) - PoseNumbers(rm, tm)).head<5>() / (2 * eps);
    }
    const Eigen::Matrix<double, 5, 5> c = scale * J * frame_joint[i] * J.transpose();
    frame_sigma_[i] = SigmaOf(c);
  }
}

Result Refinement::MakeResult(const std::string& name) const {
  Result result;
  result.dataset = name;
  result.method = "refined";
  for (size_t i = 0; i < frames_.size(); ++i) {
    const FrameState& f = frames_[i];
    FrameResult fr;
    fr.id = f.frame->id;
    if (f.closed_form) fr.pose_closed_form = f.closed_form->Pose();
    if (!f.in_problem) {
      fr.ok = false;
      fr.error = f.error.empty() ? "frame " + fr.id + ": not refined" : f.error;
      fr.pose_closed_form.reset();
      result.frames.push_back(fr);
      continue;
    }
    const auto [r, t] = CameraPose(f);
    fr.pose = ToGroundPose(r, t, f.x_observed && per_frame());
    // Pixel residuals of this frame.
    double sum = 0.0;
    int inliers = 0;
    const std::vector<double> residuals = PixelResiduals(f);
    for (double px : residuals) {
      sum += px * px;
      if (std::abs(px) <= 3.0 * std::max(a_posteriori_sigma_, 1e-12)) ++inliers;
    }
    fr.rms_px = residuals.empty() ? 0.0 : std::sqrt(sum / residuals.size());
    fr.inliers = inliers;
    if (frame_sigma_[i]) fr.sigma = frame_sigma_[i];
    const GroundPose& p = fr.pose;
    const bool finite = std::isfinite(p.yaw) && std::isfinite(p.pitch) && std::isfinite(p.roll) &&
                        std::isfinite(p.height) && std::isfinite(p.lateral);
    if (!finite || !(p.height > 0.0)) {
      fr = FrameResult();
      fr.id = f.frame->id;
      fr.error = "frame " + fr.id + ": the refinement diverged for this frame";
    } else {
      fr.ok = true;
    }
    result.frames.push_back(fr);
  }
  if (!per_frame()) {
    const Eigen::Matrix3d r = GroundFromCameraRotation(
        mount_[problems::kMountYaw], mount_[problems::kMountPitch], mount_[problems::kMountRoll]);
    result.mount = ToGroundPose(r,
                                Eigen::Vector3d(dataset_.camera_x, mount_[problems::kMountLateral],
                                                mount_[problems::kMountHeight]),
                                false);
    if (mount_sigma_) result.mount_sigma = mount_sigma_;
    const char* names[5] = {"yaw", "pitch", "roll", "lateral", "height"};  // mount block order
    for (const char* key : {"yaw", "pitch", "roll", "height", "lateral"}) {
      for (int k = 0; k < 5; ++k) {
        if (mount_held_[k] && std::string(names[k]) == key)
          result.mount_unobservable.push_back(key);
      }
    }
  }
  if (options_.free_fx || options_.free_fy || options_.free_cx || options_.free_cy) {
    result.intrinsics =
        Result::Intrinsics{intrinsics_[0], intrinsics_[1], intrinsics_[2], intrinsics_[3]};
  }
  if (options_.estimate_offsets) {
    for (size_t s = 0; s < set_offsets_.size(); ++s) {
      result.line_offsets.emplace_back(dataset_.line_sets[s].name, set_offsets_[s]);
    }
  }
  result.UpdateCounts();
  return result;
}

Result Refinement::Run(const std::string& name) {
  options_.Check();
  dataset_.camera.Check();
  const bool temporal = std::any_of(options_.temporal_sigma.begin(), options_.temporal_sigma.end(),
                                    [](double s) { return s > 0.0; });
  if (temporal) {
    for (const Frame& f : dataset_.frames) {
      if (!f.time) {
        throw InputError("temporal_sigma needs frames[].time, and frame " + f.id + " has none");
      }
    }
  }
  const auto start = std::chrono::steady_clock::now();
  SeedFrames();
  // Whitening: the given pixel sigma, or the closed form's residuals.
  if (options_.pixel_sigma > 0.0) {
    sigma_px_ = options_.pixel_sigma;
  } else {
    sigma_px_ = SeedPixelSigma();
  }
  sigma_vp_ = options_.vanishing_point_sigma > 0.0 ? options_.vanishing_point_sigma : sigma_px_;
  AddParameterBlocks();
  for (FrameState& f : frames_) {
    if (f.in_problem) AddObservations(f);
  }
  AddPriors();
  Solve();
  EstimateNoise();
  ComputeCovariance();
  Result result = MakeResult(name);
  result.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace

const char* RefineModelName(RefineModel model) {
  return model == RefineModel::kPerFrame ? "per_frame" : "mount";
}

RefineModel ParseRefineModel(const std::string& name) {
  if (name == "per_frame" || name == "per-frame") return RefineModel::kPerFrame;
  if (name == "mount") return RefineModel::kMount;
  throw InputError("model: '" + name + "' is not one of per_frame, mount");
}

const char* LossTypeName(LossType loss) {
  switch (loss) {
    case LossType::kTrivial:
      return "trivial";
    case LossType::kHuber:
      return "huber";
    case LossType::kCauchy:
      return "cauchy";
    case LossType::kSoftL1:
      return "soft_l1";
  }
  return "?";
}

LossType ParseLossType(const std::string& name) {
  for (LossType t : {LossType::kTrivial, LossType::kHuber, LossType::kCauchy, LossType::kSoftL1}) {
    if (name == LossTypeName(t)) return t;
  }
  if (name == "soft-l1" || name == "soft_l_one") return LossType::kSoftL1;
  throw InputError("loss: '" + name + "' is not one of trivial, huber, cauchy, soft_l1");
}

const char* LinearSolverName(LinearSolver solver) {
  switch (solver) {
    case LinearSolver::kAuto:
      return "auto";
    case LinearSolver::kDenseSchur:
      return "dense_schur";
    case LinearSolver::kSparseSchur:
      return "sparse_schur";
    case LinearSolver::kIterativeSchur:
      return "iterative_schur";
    case LinearSolver::kSparseNormalCholesky:
      return "sparse_normal_cholesky";
    case LinearSolver::kDenseQr:
      return "dense_qr";
  }
  return "?";
}

LinearSolver ParseLinearSolver(const std::string& name) {
  for (LinearSolver s : {LinearSolver::kAuto, LinearSolver::kDenseSchur, LinearSolver::kSparseSchur,
                         LinearSolver::kIterativeSchur, LinearSolver::kSparseNormalCholesky,
                         LinearSolver::kDenseQr}) {
    if (name == LinearSolverName(s)) return s;
  }
  throw InputError("linear solver: '" + name +
                   "' is not one of auto, dense_schur, sparse_schur, iterative_schur, "
                   "sparse_normal_cholesky, dense_qr");
}

void RefineOptions::Check() const {
  const auto fail = [](const std::string& what) { throw InputError(what); };
  if (!(loss_scale > 0.0 && std::isfinite(loss_scale))) {
    fail("loss_scale: must be a positive number of pixels");
  }
  if (!(pixel_sigma >= 0.0 && std::isfinite(pixel_sigma))) {
    fail("pixel_sigma: must be >= 0 (0: estimate from the data)");
  }
  if (!(vanishing_point_sigma >= 0.0 && std::isfinite(vanishing_point_sigma))) {
    fail("vanishing_point_sigma: must be >= 0 (0: the pixel sigma)");
  }
  const char* temporal_names[5] = {"yaw", "pitch", "roll", "height", "lateral"};
  for (int k = 0; k < 5; ++k) {
    if (!(temporal_sigma[k] >= 0.0 && std::isfinite(temporal_sigma[k]))) {
      fail(std::string("temporal_sigma.") + temporal_names[k] + ": must be >= 0 (0: off)");
    }
  }
  const std::pair<const char*, double> body[5] = {{"body_pitch_sigma", body_pitch_sigma},
                                                  {"body_roll_sigma", body_roll_sigma},
                                                  {"body_heave_sigma", body_heave_sigma},
                                                  {"heading_sigma", heading_sigma},
                                                  {"lateral_sigma", lateral_sigma}};
  for (const auto& [name, value] : body) {
    if (!(value >= 0.0) || std::isnan(value)) {
      fail(std::string(name) + ": must be >= 0 (0: held at zero; infinity: no prior)");
    }
  }
  if (threads < 1) fail("threads: must be at least 1");
  if (max_iterations < 1) fail("max_iterations: must be at least 1");
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"function_tolerance", function_tolerance},
        {"gradient_tolerance", gradient_tolerance},
        {"parameter_tolerance", parameter_tolerance}}) {
    if (!(value >= 0.0 && value < 1.0)) fail(std::string(name) + ": must lie in [0, 1)");
  }
}

Result Refine(const Dataset& dataset, const RefineOptions& options,
              const std::string& dataset_name) {
  Refinement refinement(dataset, options, nullptr);
  return refinement.Run(dataset_name);
}

Result Refine(const Dataset& dataset, const std::vector<std::optional<GroundPose>>& initial,
              const RefineOptions& options, const std::string& dataset_name) {
  if (initial.size() != dataset.frames.size()) {
    throw InputError("initial poses: " + std::to_string(initial.size()) + " given for " +
                     std::to_string(dataset.frames.size()) + " frames");
  }
  Refinement refinement(dataset, options, &initial);
  return refinement.Run(dataset_name);
}

}  // namespace groundcal
