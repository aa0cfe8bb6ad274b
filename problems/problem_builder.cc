// The problem builder (BuildProblem() of Ceres' bundle adjuster): the parameter blocks of every
// frame and the shared ones, their manifolds and the gauge (which blocks and components are
// held), the pixel residuals with one shared robust loss, and the priors.
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/projection.h"
#include "line_residuals.h"
#include "point_residuals.h"
#include "pose_models.h"
#include "prior_residuals.h"
#include "refine_problem.h"

namespace groundcal::problems {
namespace {

// Quaternion (w, x, y, z) of a rotation matrix.
void ToQuaternion(const Eigen::Matrix3d& r, double* q) {
  const Eigen::Quaterniond e(r);
  q[0] = e.w();
  q[1] = e.x();
  q[2] = e.y();
  q[3] = e.z();
}

// Indices of the true entries, ascending (the constant components of a SubsetManifold).
template <size_t N>
std::vector<int> HeldIndices(const std::array<bool, N>& held) {
  std::vector<int> indices;
  for (size_t k = 0; k < N; ++k) {
    if (held[k]) indices.push_back(static_cast<int>(k));
  }
  return indices;
}

// A block of `size` numbers with the components `held` constant: the whole block constant, a
// SubsetManifold, or nothing.
void HoldComponents(RefineProblem* p, double* block, int size, const std::vector<int>& held) {
  if (static_cast<int>(held.size()) == size) {
    p->problem->SetParameterBlockConstant(block);
  } else if (!held.empty()) {
    p->manifolds.push_back(std::make_unique<ceres::SubsetManifold>(size, held));
    p->problem->SetManifold(block, p->manifolds.back().get());
  }
}

// per_frame: each frame's rotation on the quaternion manifold and its centre, X held where the
// frame does not observe it and lateral where it is known.
void AddPerFrameBlocks(RefineProblem* p, const std::vector<int>& seeded) {
  for (size_t i = 0; i < p->frames.size(); ++i) {
    FrameState& f = p->frames[i];
    if (f.views.empty() && f.points.empty()) continue;
    const ClosedFormSolution* seed = FrameSeed(*p, i, seeded);
    if (seed == nullptr) {
      f.error +=
          "; not refined: the closed form cannot seed it (a temporal prior or the "
          "mount model would seed it from other frames)";
      continue;
    }
    ToQuaternion(seed->pose.rotation, f.quaternion);
    Eigen::Map<Eigen::Vector3d>(f.centre) = seed->pose.translation;
    if (!seed->x_observed || !f.x_observed) f.centre[0] = p->dataset.camera_x;
    if (f.frame->lateral) f.centre[1] = *f.frame->lateral;
    p->manifolds.push_back(std::make_unique<ceres::QuaternionManifold>());
    p->problem->AddParameterBlock(f.quaternion, 4, p->manifolds.back().get());
    std::vector<int> held;
    if (!f.x_observed) held.push_back(0);     // X is not observed
    if (f.frame->lateral) held.push_back(1);  // lateral is known
    p->problem->AddParameterBlock(f.centre, 3);
    if (!held.empty()) {
      p->manifolds.push_back(std::make_unique<ceres::SubsetManifold>(3, held));
      p->problem->SetManifold(f.centre, p->manifolds.back().get());
    }
    f.in_problem = true;
  }
}

// mount: the mount and every frame's body. Each body component duplicates a mount component, so
// the gauge fixes the split (refine.h): a body component with sigma 0 is held at 0; one with no
// prior (infinity) is free and holds its mount component at the seed, which is then reported as
// not observable.
void AddMountBlocks(RefineProblem* p, const std::vector<int>& seeded) {
  const std::array<double, 5> mount = MountSeed(*p, seeded);
  std::copy(mount.begin(), mount.end(), p->mount);
  std::array<bool, 5> body_held{};
  ceres::Manifold* body_manifold = AddMountBlock(p, &body_held);
  const std::vector<int> held = HeldIndices(body_held);
  for (FrameState& f : p->frames) {
    if (f.views.empty()) continue;
    for (int k : held) f.body[k] = 0.0;
    p->problem->AddParameterBlock(f.body, 5, body_manifold);
    if (held.size() == 5) p->problem->SetParameterBlockConstant(f.body);
    f.in_problem = true;
  }
}

// The shared blocks: the line groups' shifts (refined with estimate_offsets where the set's
// offsets are not exact, else held at 0) and the intrinsics (SubsetManifold over the ones not
// freed).
void AddSharedBlocks(RefineProblem* p) {
  for (FrameState& f : p->frames) {
    if (!f.in_problem) continue;
    for (const auto& blocks : f.lines) {
      for (double* b : blocks) {
        if (!p->problem->HasParameterBlock(b)) p->problem->AddParameterBlock(b, 1);
      }
    }
  }
  for (size_t s = 0; s < p->set_shifts.size(); ++s) {
    const double sigma = p->dataset.line_sets[s].offset_sigma;
    for (double& b : p->set_shifts[s]) {
      if (!p->problem->HasParameterBlock(&b)) continue;
      if (!p->options.estimate_offsets || sigma == 0.0) p->problem->SetParameterBlockConstant(&b);
    }
  }
  if (p->problem->HasParameterBlock(&p->zero_shift)) {
    p->problem->SetParameterBlockConstant(&p->zero_shift);
  }
  p->problem->AddParameterBlock(p->intrinsics, 4);
  const RefineOptions& o = p->options;
  HoldComponents(p, p->intrinsics, 4,
                 HeldIndices(std::array<bool, 4>{!o.free_fx, !o.free_fy, !o.free_cx, !o.free_cy}));
}

template <typename Model>
void AddLineObservations(const Model& model, RefineProblem* p, FrameState* f) {
  for (size_t v = 0; v < f->views.size(); ++v) {
    const LineSetView& view = f->views[v];
    const Eigen::Vector3d u = GroundDirection(view.direction_deg);
    for (size_t k = 0; k < view.points.size(); ++k) {
      double* shift = f->lines[v][k];
      const double nominal = view.offsets[k];
      const bool slope = view.vanishing_point && view.points[k].size() == 1;
      if (!slope) {
        // One block for the whole line; a robust loss by reweighting (SolveProblem).
        auto* cost = new LinePointsResidual<Model>(model, u, view.points[k], p->sigma_px, nominal);
        const ceres::ResidualBlockId id = p->problem->AddResidualBlock(
            cost, nullptr, p->BlockA(*f), p->BlockB(*f), shift, p->intrinsics);
        f->pixel_residuals.push_back(id);
        p->reweighted.emplace_back(id, cost);
        continue;
      }
      for (const Eigen::Vector2d& px : view.points[k]) {
        f->pixel_residuals.push_back(p->problem->AddResidualBlock(
            SlopeResidual<Model>::Create(model, u, px, *view.vanishing_point, p->sigma_px, nominal),
            p->loss.get(), p->BlockA(*f), p->BlockB(*f), shift, p->intrinsics));
      }
    }
    if (view.vanishing_point) {
      p->problem->AddResidualBlock(
          VanishingPointResidual<Model>::Create(model, u, *view.vanishing_point, p->sigma_vp),
          p->loss.get(), p->BlockA(*f), p->BlockB(*f), p->intrinsics);
    }
  }
}

template <typename Model>
void AddPointObservations(const Model& model, RefineProblem* p, FrameState* f) {
  for (const GroundPointObservation& g : f->points) {
    f->pixel_residuals.push_back(p->problem->AddResidualBlock(
        GroundPointResidual<Model>::Create(model, g.ground, g.pixel, p->sigma_px), p->loss.get(),
        p->BlockA(*f), p->BlockB(*f), p->intrinsics));
  }
}

// The prior on each refined line group's shift: the dataset's offsets are measured to
// offset_sigma, each group on its own (dataset-format.md). Every group is free under it, none
// the gauge: the lines' common shift, which the camera's lateral imitates, is known to the
// prior's sigma / sqrt(groups), and the lateral's sigma carries that.
void AddOffsetPriors(RefineProblem* p) {
  if (!p->options.estimate_offsets) return;
  for (size_t s = 0; s < p->set_shifts.size(); ++s) {
    const double sigma = p->dataset.line_sets[s].offset_sigma;
    if (sigma == 0.0) continue;
    for (double& b : p->set_shifts[s]) {
      if (!p->problem->HasParameterBlock(&b)) continue;  // a group no frame observed
      p->problem->AddResidualBlock(OffsetPrior::Create(sigma), nullptr, &b);
    }
  }
}

// The mount model's zero-mean prior on each frame's body (components with a finite sigma > 0).
void AddMotionPriors(RefineProblem* p) {
  const std::array<double, 5> w = BodyPriorWeights(p->options);
  if (std::all_of(w.begin(), w.end(), [](double v) { return v == 0.0; })) return;
  for (FrameState& f : p->frames) {
    if (f.in_problem) p->problem->AddResidualBlock(MotionPrior::Create(w), nullptr, f.body);
  }
}

// Temporal smoothness between consecutive frames in the problem: on the per-frame poses or on
// the bodies.
void AddTemporalPriors(RefineProblem* p) {
  if (!HasTemporalPrior(p->options)) return;
  std::array<double, 5> per_sqrt_s{};  // in the block's order, radians and metres
  for (const PoseParameter q : kAllPoseParameters) {
    const double sigma = p->options.temporal_sigma[Index(q)];
    per_sqrt_s[p->per_frame() ? Index(q) : BodyIndex(q)] = IsAngle(q) ? sigma * kDegToRad : sigma;
  }
  FrameState* prev = nullptr;
  for (FrameState& f : p->frames) {
    if (!f.in_problem) continue;
    if (prev != nullptr) {
      const double dt = std::max(*f.frame->time - *prev->frame->time, 1e-6);
      const std::array<double, 5> w = RandomWalkWeights(per_sqrt_s, dt);
      if (p->per_frame()) {
        p->problem->AddResidualBlock(PoseTemporalResidual::Create(w), nullptr, prev->quaternion,
                                     prev->centre, f.quaternion, f.centre);
      } else {
        p->problem->AddResidualBlock(BodyTemporalResidual::Create(w), nullptr, prev->body, f.body);
      }
    }
    prev = &f;
  }
}

}  // namespace

void AddObservations(RefineProblem* p, FrameState* f) {
  if (p->per_frame()) {
    AddLineObservations(PerFramePose(), p, f);
    AddPointObservations(PerFramePose(), p, f);
  } else {
    AddLineObservations(MountPose{p->dataset.camera_x}, p, f);
  }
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

double BodySigma(const RefineOptions& options, PoseParameter parameter) {
  switch (parameter) {
    case PoseParameter::kYaw:
      return options.heading_sigma;
    case PoseParameter::kPitch:
      return options.body_pitch_sigma;
    case PoseParameter::kRoll:
      return options.body_roll_sigma;
    case PoseParameter::kHeight:
      return options.body_heave_sigma;
    case PoseParameter::kLateral:
      break;
  }
  return options.lateral_sigma;
}

std::array<double, 5> BodyPriorWeights(const RefineOptions& options) {
  std::array<double, 5> w{};
  for (const PoseParameter q : kAllPoseParameters) {
    const double sigma = BodySigma(options, q) * (IsAngle(q) ? kDegToRad : 1.0);
    w[BodyIndex(q)] = (sigma > 0.0 && std::isfinite(sigma)) ? 1.0 / sigma : 0.0;
  }
  return w;
}

void WarnOfTightPriors(const RefineProblem& p) {
  const std::array<double, 5> w = BodyPriorWeights(p.options);
  std::vector<const FrameState*> frames;
  for (const FrameState& f : p.frames) {
    if (f.in_problem) frames.push_back(&f);
  }
  if (static_cast<int>(frames.size()) < kMinFramesForTightPriorWarning) return;
  static const char* const kNames[] = {"heading", "body pitch", "body roll", "heave", "lateral"};
  static const char* const kFlags[] = {"--heading-sigma", "--body-pitch-sigma", "--body-roll-sigma",
                                       "--body-heave-sigma", "--lateral-sigma"};
  for (const PoseParameter q : kAllPoseParameters) {
    const int k = BodyIndex(q);
    if (w[k] == 0.0) continue;
    double sum = 0.0;
    for (const FrameState* f : frames) sum += f->body[k] * f->body[k];
    // In the body block's units (radians, m), as the weight.
    const double rms = std::sqrt(sum / frames.size());
    if (rms * w[k] <= 1.5) continue;
    const double unit = IsAngle(q) ? kRadToDeg : 1.0;
    const char* name = IsAngle(q) ? " deg" : " m";
    LOG(WARNING) << "the " << kNames[Index(q)] << " moved " << rms * unit << name
                 << " RMS over the drive, but its zero-mean prior has sigma " << unit / w[k] << name
                 << " (" << kFlags[Index(q)]
                 << "): a prior far tighter than the motion pulls the mount's other numbers; "
                 << "set it nearer the motion's RMS";
  }
}

ceres::Manifold* AddMountBlock(RefineProblem* p, std::array<bool, 5>* body_held) {
  *body_held = {};
  p->mount_held = {};
  for (const PoseParameter q : kAllPoseParameters) {
    const double sigma = BodySigma(p->options, q);
    if (sigma == 0.0) (*body_held)[BodyIndex(q)] = true;
    if (std::isinf(sigma)) p->mount_held[MountIndex(q)] = true;
  }
  p->problem->AddParameterBlock(p->mount, 5);
  HoldComponents(p, p->mount, 5, HeldIndices(p->mount_held));
  const std::vector<int> held = HeldIndices(*body_held);
  if (held.empty() || held.size() == 5) return nullptr;
  p->manifolds.push_back(std::make_unique<ceres::SubsetManifold>(5, held));
  return p->manifolds.back().get();
}

bool RefineProblem::AnyFrameInProblem() const {
  return std::any_of(frames.begin(), frames.end(),
                     [](const FrameState& f) { return f.in_problem; });
}

void BuildProblem(RefineProblem* p) {
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  p->problem = std::make_unique<ceres::Problem>(problem_options);
  // The loss acts on whitened residuals: its scale in pixels becomes loss_scale / sigma.
  p->loss = MakeLoss(p->options.loss, p->options.loss_scale / p->sigma_px);
  const CameraIntrinsics& c = p->dataset.camera;
  p->intrinsics[0] = c.fx;
  p->intrinsics[1] = c.fy;
  p->intrinsics[2] = c.cx;
  p->intrinsics[3] = c.cy;

  const std::vector<int> seeded = SeededFrames(*p);
  if (seeded.empty()) {
    // As SolveDataset reports frames it cannot solve: every frame failed, each with its reason.
    for (FrameState& f : p->frames) {
      if (f.views.empty() && f.points.empty()) continue;  // "no line observations to refine"
      f.error +=
          "; not refined: no frame of the dataset can be solved in closed form, so nothing "
          "seeds the refinement";
    }
    return;
  }
  if (p->per_frame()) {
    AddPerFrameBlocks(p, seeded);
  } else {
    AddMountBlocks(p, seeded);
  }
  AddSharedBlocks(p);
  for (FrameState& f : p->frames) {
    if (f.in_problem) AddObservations(p, &f);
  }
  AddOffsetPriors(p);
  if (!p->per_frame()) AddMotionPriors(p);
  AddTemporalPriors(p);
}

}  // namespace groundcal::problems
