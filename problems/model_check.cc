// The self-check of a refinement (model_check.h): the mount model against the per-frame
// model on the same frames, and the residuals against a given pixel sigma.
#include "groundcal/model_check.h"

#include <cmath>
#include <cstdio>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "groundcal/error.h"
#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"
#include "refine_problem.h"

namespace groundcal {

std::optional<double> ResidualRms(const Result& result) {
  double squares = 0.0;
  int frames = 0;
  for (const FrameResult& f : result.frames) {
    if (!f.ok || !f.rms_px) continue;
    squares += *f.rms_px * *f.rms_px;
    ++frames;
  }
  if (frames == 0) return std::nullopt;
  return std::sqrt(squares / frames);
}

namespace {

const char* const kBodyNames[] = {"heading", "pitch", "roll", "heave", "lateral"};

// The body's motion about the mount in each frame the mount model solved, as the mount model
// composes them (problems/pose_models.h, MountPose): R_gc = R_body R_mount and t = (0, lateral,
// heave) + R_body (x, mount lateral, mount height); heading, pitch, roll in degrees.
std::vector<GroundPose> BodyMotion(const Dataset& dataset, const Result& refined) {
  std::vector<GroundPose> body;
  if (!refined.mount) return body;
  const GroundFromCamera mount = GroundFromCamera::FromPose(*refined.mount, dataset.camera_x);
  for (const FrameResult& f : refined.frames) {
    if (!f.ok) continue;
    const GroundFromCamera frame = GroundFromCamera::FromPose(f.pose, dataset.camera_x);
    const Eigen::Matrix3d r_body = frame.rotation * mount.rotation.transpose();
    // VehicleRotation's angles: those of the camera whose R_gc is R_body N.
    const Eigen::Vector3d angles =
        YawPitchRoll<double>(r_body * GroundFromCameraRotation(0.0, 0.0, 0.0)) * kRadToDeg;
    const Eigen::Vector3d t = frame.translation - r_body * mount.translation;
    GroundPose b;
    b.yaw = angles.x();
    b.pitch = angles.y();
    b.roll = angles.z();
    b.height = t.z();
    b.lateral = t.y();
    body.push_back(b);
  }
  return body;
}

}  // namespace

ModelCheck CheckModel(const Dataset& dataset, const Result& refined, const RefineOptions& options,
                      const std::string& per_frame_advice, const ModelCheckOptions& limits) {
  ModelCheck check;
  const std::optional<double> rms = ResidualRms(refined);
  if (!rms) return check;  // nothing solved: nothing to check (the caller says so)
  check.rms_px = *rms;
  char text[400];
  if (refined.mount) {
    // The per-frame model on the frames the mount solved, with the same loss and priors.
    std::set<std::string> solved;
    for (const FrameResult& f : refined.frames)
      if (f.ok) solved.insert(f.id);
    Dataset same = dataset;
    same.frames.clear();
    for (const Frame& f : dataset.frames)
      if (solved.count(f.id)) same.frames.push_back(f);
    RefineOptions per_frame = options;
    per_frame.model = RefineModel::kPerFrame;
    per_frame.covariance = false;
    try {
      check.per_frame_rms_px = ResidualRms(Refine(same, per_frame, refined.dataset));
    } catch (const DegenerateError&) {
      // The per-frame model cannot be solved on these frames: nothing to compare with.
    }
    // The residuals may be small because the body took up what the mount does not explain:
    // the body's motion about the mount against its prior.
    const std::vector<GroundPose> body = BodyMotion(dataset, refined);
    for (const PoseParameter p : kAllPoseParameters) {
      const double sigma = problems::BodySigma(options, p);
      if (body.empty() || !(sigma > 0.0) || !std::isfinite(sigma)) continue;
      double sum = 0.0;
      for (const GroundPose& b : body) sum += Get(b, p) * Get(b, p);
      const double rms_motion = std::sqrt(sum / body.size());
      if (rms_motion > check.body_ratio * sigma) {
        check.body_ratio = rms_motion / sigma;
        check.body_parameter = p;
      }
    }
    const double per_frame_rms = check.per_frame_rms_px.value_or(check.rms_px);
    if (check.rms_px > limits.max_mount_rms_ratio * per_frame_rms &&
        check.rms_px - per_frame_rms > limits.min_excess_px) {
      check.fits = false;
      std::snprintf(text, sizeof text,
                    "the frames do not share one mount: residual %.2f px against %.2f px per "
                    "frame; for photographs taken by hand use %s (a camera that moved during the "
                    "recording, or wrong intrinsics, show the same)",
                    check.rms_px, per_frame_rms, per_frame_advice.c_str());
      check.problem = text;
      return check;
    }
    if (check.body_ratio > limits.max_body_ratio) {
      const PoseParameter p = *check.body_parameter;
      const double sigma = problems::BodySigma(options, p);
      check.fits = false;
      std::snprintf(text, sizeof text,
                    "the frames do not share one mount: the body's %s about it moved %.3g %s RMS, "
                    "%.0f times its prior's sigma of %.3g %s (residual %.2f px against %.2f px "
                    "per frame); for photographs taken by hand use %s (for a body that moves that "
                    "much, give its prior that sigma)",
                    kBodyNames[Index(p)], check.body_ratio * sigma, PoseParameterUnit(p),
                    check.body_ratio, sigma, PoseParameterUnit(p), check.rms_px, per_frame_rms,
                    per_frame_advice.c_str());
      check.problem = text;
      return check;
    }
  }
  if (options.pixel_sigma > 0.0) {
    check.pixel_sigma = options.pixel_sigma;
    if (check.rms_px > limits.max_sigma_ratio * options.pixel_sigma) {
      check.fits = false;
      std::snprintf(text, sizeof text,
                    "the model does not explain the frames: residual %.2f px against the pixel "
                    "sigma of %.2f px given; the camera's intrinsics or distortion, or the target, "
                    "are not those of these frames (or the sigma is too small)",
                    check.rms_px, options.pixel_sigma);
      check.problem = text;
    }
  }
  return check;
}

RefineModel CalibrationModel(const Target& target) {
  return target.chessboard ? RefineModel::kPerFrame : CalibrationDefaults().model;
}

std::string CalibrationModelChoice(const Target& target, const std::string& mount_option) {
  if (CalibrationModel(target) == CalibrationDefaults().model) return "";
  return "the per-frame model: the target is a chessboard, so each photograph has its own pose (a "
         "board held by hand or moved between photographs); " +
         mount_option + " for a board and a camera that stayed still";
}

}  // namespace groundcal
