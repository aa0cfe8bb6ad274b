// The self-check of a calibration's answer (groundcal calibrate, the Python module's calibrate):
// whether the refinement's model explains what the frames show, and the model a calibration takes
// where the caller chose none (problems/model_check.cc).
#pragma once

#include <optional>
#include <string>

#include "groundcal/dataset.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "groundcal/target.h"

namespace groundcal {

// The self-check of a refinement (groundcal calibrate, the Python module's calibrate): whether
// the model explains what the frames show. On the frames the refinement solved:
//  - the mount model against the per-frame model: a mount whose residual RMS is more than
//    max_mount_rms_ratio times the per-frame model's on the same frames (refined with the same
//    options but model per_frame, without covariance), and more than min_excess_px above it, does
//    not fit: the frames do not share one mount (photographs taken by hand, a camera that moved
//    during the recording, wrong intrinsics);
//  - the mount model's body motion against its priors (max_body_ratio): a body that moved far
//    beyond its prior took up what one mount does not explain;
//  - the residual RMS against the pixel sigma, where the options give one (pixel_sigma > 0):
//    more than max_sigma_ratio times it does not fit (wrong intrinsics or distortion, a target
//    that is not what the frames show, or too small a sigma). With pixel_sigma 0 the noise is
//    estimated from these residuals, and this comparison would say nothing.
// Measured (README, "Measured figures"): simulated drives, the mount within a few per cent of the
// per-frame model's RMS; Bouguet's photographs, taken by hand, far from it.
struct ModelCheckOptions {
  double max_mount_rms_ratio = 2.0;
  double min_excess_px = 0.1;  // px; below it a ratio says nothing (noise-free data)
  double max_sigma_ratio = 3.0;
  // The body's motion about the mount (each component with a prior: pitch, roll, heave, and
  // heading or lateral where given one) at most this many times its prior's sigma, RMS over the
  // frames: the mount model takes up any motion in the body, so that its residuals alone can be
  // small for photographs taken by hand (12 such frames: 0.63 px against 0.29 px per frame, the
  // body 12 times its prior: model_check_test). Refine warns of a body beyond 1.5 times its prior.
  double max_body_ratio = 3.0;
};

struct ModelCheck {
  bool fits = true;
  double rms_px = 0.0;  // the refinement's residual RMS over the frames it solved
  // The per-frame model's on the same frames (checked with the mount model).
  std::optional<double> per_frame_rms_px;
  std::optional<double> pixel_sigma;  // the pixel sigma given (RefineOptions::pixel_sigma > 0)
  // The mount model's body component that moved most against its prior's sigma, and that ratio
  // (RMS over the frames; 0 without a mount or a prior).
  std::optional<PoseParameter> body_parameter;
  double body_ratio = 0.0;
  // When it does not fit, in words, with the numbers and what to do: "the frames do not share
  // one mount: residual 113.65 px against 0.15 px per frame; for photographs taken by hand use
  // <per_frame_advice>".
  std::string problem;
};

// The residual RMS over the solved frames of a result: the root of the mean of the frames'
// squared rms_px (as calibration.yaml's rms_px); nullopt without a frame that has one.
std::optional<double> ResidualRms(const Result& result);

// Checks `refined`, the refinement of `dataset` with `options` (see ModelCheckOptions).
// `per_frame_advice` is how the caller's user asks for the per-frame model ("--model per_frame",
// "model='per_frame'"). Throws as Refine does.
ModelCheck CheckModel(const Dataset& dataset, const Result& refined, const RefineOptions& options,
                      const std::string& per_frame_advice = "the per-frame model",
                      const ModelCheckOptions& check = {});

// A calibration's model where the caller chose none: the per-frame model for a target that says
// the camera is held by hand or moved between photographs (a chessboard: its pose is the board's,
// laid anywhere), the mount model (CalibrationDefaults) otherwise.
RefineModel CalibrationModel(const Target& target);
// Why CalibrationModel chose what it chose, in words, where that is not the mount model
// (otherwise empty); `mount_option` is how the caller's user asks for the mount instead
// ("--model mount", "model='mount'").
std::string CalibrationModelChoice(const Target& target, const std::string& mount_option);

}  // namespace groundcal
