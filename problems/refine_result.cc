// The Result of a refinement: every frame's refined pose (or why it has none), its residuals and
// sigma, and the shared blocks that were estimated (mount, intrinsics, offsets).
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/result.h"
#include "pose_models.h"
#include "refine_problem.h"

namespace groundcal::problems {
namespace {

GroundPose ToGroundPose(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, bool with_x) {
  GroundFromCamera g;
  g.rotation = r;
  g.translation = t;
  return g.ToPose(with_x);
}

FrameResult MakeFrameResult(const RefineProblem& p, size_t i, const NoiseEstimate& noise,
                            const Uncertainty& uncertainty) {
  const FrameState& f = p.frames[i];
  FrameResult fr;
  fr.id = f.frame->id;
  if (f.closed_form) fr.pose_closed_form = f.closed_form->Pose();
  if (!f.in_problem) {
    fr.ok = false;
    fr.error = f.error.empty() ? "frame " + fr.id + ": not refined" : f.error;
    fr.pose_closed_form.reset();
    return fr;
  }
  const auto [r, t] = p.CameraPose(f);
  fr.pose = ToGroundPose(r, t, f.x_observed && p.per_frame());
  // Pixel residuals of this frame.
  double sum = 0.0;
  int inliers = 0;
  const std::vector<double> residuals = PixelResiduals(p, f);
  for (double px : residuals) {
    sum += px * px;
    if (std::abs(px) <= 3.0 * std::max(noise.a_posteriori_sigma, 1e-12)) ++inliers;
  }
  fr.rms_px = residuals.empty() ? 0.0 : std::sqrt(sum / residuals.size());
  fr.inliers = inliers;
  if (uncertainty.frame_sigma[i]) fr.sigma = uncertainty.frame_sigma[i];
  fr.warnings = f.warnings;
  if (!uncertainty.frame_warnings[i].empty()) fr.warnings.push_back(uncertainty.frame_warnings[i]);
  // The mount's sigma, left out, is every frame's business (their poses are the mount's).
  if (!uncertainty.mount_warning.empty()) fr.warnings.push_back(uncertainty.mount_warning);
  const std::string yaw_roll = YawRollWarning(fr.pose);
  if (!yaw_roll.empty()) fr.warnings.push_back(yaw_roll);
  const std::string implausible = IsFinite(fr.pose) ? ImplausiblePose(fr.pose) : "not finite";
  if (!implausible.empty()) {
    fr = FrameResult();
    fr.id = f.frame->id;
    fr.error = "frame " + fr.id + ": the refinement diverged for this frame (" + implausible + ")";
  } else {
    fr.ok = true;
  }
  return fr;
}

}  // namespace

std::pair<Eigen::Matrix3d, Eigen::Vector3d> RefineProblem::CameraPose(const FrameState& f) const {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  if (per_frame()) {
    PerFramePose()(f.quaternion, f.centre, &r, &t);
  } else {
    MountPose{dataset.camera_x}(mount, f.body, &r, &t);
  }
  return {r, t};
}

Result MakeResult(const RefineProblem& p, const NoiseEstimate& noise,
                  const Uncertainty& uncertainty, const std::string& name) {
  Result result;
  result.dataset = name;
  result.method = "refined";
  for (size_t i = 0; i < p.frames.size(); ++i) {
    result.frames.push_back(MakeFrameResult(p, i, noise, uncertainty));
  }
  if (!p.per_frame() && p.AnyFrameInProblem()) {
    using P = PoseParameter;
    const Eigen::Matrix3d r =
        GroundFromCameraRotation(p.mount[MountIndex(P::kYaw)], p.mount[MountIndex(P::kPitch)],
                                 p.mount[MountIndex(P::kRoll)]);
    result.mount =
        ToGroundPose(r,
                     Eigen::Vector3d(p.dataset.camera_x, p.mount[MountIndex(P::kLateral)],
                                     p.mount[MountIndex(P::kHeight)]),
                     false);
    if (uncertainty.mount_sigma) result.mount_sigma = uncertainty.mount_sigma;
    for (const PoseParameter q : kAllPoseParameters) {
      if (p.mount_held[MountIndex(q)]) result.mount_unobservable.push_back(PoseParameterName(q));
    }
  }
  if (result.mount) {
    // A mount no reader would take back (a height below the ground, say) is not an answer, and
    // neither are the frames' poses made from it.
    const std::string implausible = ImplausiblePose(*result.mount);
    if (!implausible.empty()) {
      for (FrameResult& frame : result.frames) {
        if (!frame.ok) continue;
        FrameResult failed;
        failed.id = frame.id;
        failed.error = "frame " + frame.id + ": the mount model diverged (" + implausible + ")";
        frame = std::move(failed);
      }
      result.mount.reset();
      result.mount_sigma.reset();
      result.mount_unobservable.clear();
    }
  }
  const RefineOptions& o = p.options;
  if (!p.AnyFrameInProblem()) {  // nothing refined: no shared block to report
    result.UpdateCounts();
    return result;
  }
  if (o.free_fx || o.free_fy || o.free_cx || o.free_cy) {
    result.intrinsics =
        Result::Intrinsics{p.intrinsics[0], p.intrinsics[1], p.intrinsics[2], p.intrinsics[3]};
    // Freed intrinsics can run off to a camera no lens makes (fx < 0 on frames that do not
    // constrain them); poses refined with it are not an answer.
    CameraIntrinsics refined = p.dataset.camera;
    refined.fx = p.intrinsics[0];
    refined.fy = p.intrinsics[1];
    refined.cx = p.intrinsics[2];
    refined.cy = p.intrinsics[3];
    try {
      refined.Check("the refined intrinsics", "intrinsics");
    } catch (const InputError& e) {
      for (FrameResult& frame : result.frames) {
        if (!frame.ok) continue;
        FrameResult failed;
        failed.id = frame.id;
        failed.error = std::string("not refined: the freed intrinsics left the plausible range (") +
                       e.what() + ")";
        frame = std::move(failed);
      }
      result.intrinsics.reset();
      result.mount.reset();
      result.mount_sigma.reset();
      result.mount_unobservable.clear();
      result.UpdateCounts();
      return result;
    }
  }
  if (o.estimate_offsets) {
    for (size_t s = 0; s < p.set_shifts.size(); ++s) {
      const LineSet& set = p.dataset.line_sets[s];
      std::vector<double> offsets = set.offsets;
      for (size_t k = 0; k < offsets.size(); ++k) {
        offsets[k] += p.set_shifts[s][p.line_groups[s][k]];
      }
      result.line_offsets.emplace_back(set.name, offsets);
    }
  }
  result.UpdateCounts();
  return result;
}

}  // namespace groundcal::problems
