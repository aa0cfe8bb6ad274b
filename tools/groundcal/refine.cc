// groundcal refine: the closed form, then one Ceres problem over all frames and line sets. Its
// flags set RefineOptions (compare takes them too); each default is RefineOptions' own.
#include "groundcal/refine.h"

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <array>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/result.h"
#include "groundcal/tables.h"

namespace groundcal::cli {
namespace {

const RefineOptions kDefaults{};

// A sigma as a flag gives it: a number, or none (no prior).
std::string SigmaText(double sigma) { return sigma == kNoPrior ? "none" : ShortestText(sigma); }

// --temporal_sigma: five sigmas, or empty when all five are 0 (none).
std::string TemporalSigmaText(const std::array<double, 5>& sigma) {
  std::string text;
  bool any = false;
  for (const double s : sigma) {
    text += (text.empty() ? "" : ",") + SigmaText(s);
    any = any || s != 0.0;
  }
  return any ? text : "";
}

// --free_intrinsics: the names of the free intrinsics, comma-separated.
std::string FreeIntrinsicsText(const RefineOptions& o) {
  std::string text;
  for (const auto& [name, free] : {std::pair<const char*, bool>{"fx", o.free_fx},
                                   {"fy", o.free_fy},
                                   {"cx", o.free_cx},
                                   {"cy", o.free_cy}}) {
    if (free) text += (text.empty() ? "" : ",") + std::string(name);
  }
  return text;
}

// Each refinement flag (RefineFlags' order) with its text for `o`, as a command line gives it.
std::vector<std::pair<const char*, std::string>> RefineFlagTexts(const RefineOptions& o) {
  const auto boolean = [](bool b) { return std::string(b ? "true" : "false"); };
  return {{"model", RefineModelName(o.model)},
          {"loss", LossTypeName(o.loss)},
          {"loss_scale", ShortestText(o.loss_scale)},
          {"pixel_sigma", ShortestText(o.pixel_sigma)},
          {"estimate_offsets", boolean(o.estimate_offsets)},
          {"free_intrinsics", FreeIntrinsicsText(o)},
          {"temporal_sigma", TemporalSigmaText(o.temporal_sigma)},
          {"body_pitch_sigma", ShortestText(o.body_pitch_sigma)},
          {"body_roll_sigma", ShortestText(o.body_roll_sigma)},
          {"body_heave_sigma", ShortestText(o.body_heave_sigma)},
          {"heading_sigma", SigmaText(o.heading_sigma)},
          {"lateral_sigma", SigmaText(o.lateral_sigma)},
          {"linear_solver", LinearSolverName(o.linear_solver)},
          {"threads", std::to_string(o.threads)},
          {"max_iterations", std::to_string(o.max_iterations)},
          {"covariance", boolean(o.covariance)}};
}

}  // namespace
}  // namespace groundcal::cli

using groundcal::cli::kDefaults;

DEFINE_string(model, groundcal::RefineModelName(kDefaults.model),
              "refine: parameter model: per_frame (a pose per frame) or mount (one static "
              "mount + per-frame body motion)");
DEFINE_string(loss, groundcal::LossTypeName(kDefaults.loss),
              "refine: robust loss: trivial, huber, cauchy, soft_l1");
DEFINE_double(loss_scale, kDefaults.loss_scale, "refine: scale of the robust loss, px");
DEFINE_double(pixel_sigma, kDefaults.pixel_sigma,
              "refine: pixel noise sigma, px (0: estimated from the data); scales the sigma");
DEFINE_bool(estimate_offsets, kDefaults.estimate_offsets,
            "refine: free the line offsets, each line group (a set's offset_groups, or a line "
            "alone) shifted under a prior of the set's offset_sigma");
DEFINE_string(free_intrinsics, groundcal::cli::FreeIntrinsicsText(kDefaults),
              "refine: intrinsics to refine, e.g. fx,fy or fx,fy,cx,cy");
DEFINE_string(temporal_sigma, groundcal::cli::TemporalSigmaText(kDefaults.temporal_sigma),
              "refine: random-walk smoothness between frames, five numbers per sqrt(s): "
              "yaw,pitch,roll (deg),height,lateral (m); 0 switches one off; empty: none");
DEFINE_double(body_pitch_sigma, kDefaults.body_pitch_sigma,
              "refine --model mount: prior sigma of body pitch, deg (0: held at 0)");
DEFINE_double(body_roll_sigma, kDefaults.body_roll_sigma,
              "refine --model mount: prior sigma of body roll, deg (0: held at 0)");
DEFINE_double(body_heave_sigma, kDefaults.body_heave_sigma,
              "refine --model mount: prior sigma of body heave, m (0: held at 0)");
DEFINE_string(heading_sigma, groundcal::cli::SigmaText(kDefaults.heading_sigma),
              "refine --model mount: prior sigma of heading wander, deg, or none (no prior: "
              "the mount yaw is then held at its seed, not observable)");
DEFINE_string(lateral_sigma, groundcal::cli::SigmaText(kDefaults.lateral_sigma),
              "refine --model mount: prior sigma of lateral wander, m, or none (no prior: the "
              "mount lateral is then held at its seed, not observable)");
DEFINE_string(linear_solver, groundcal::LinearSolverName(kDefaults.linear_solver),
              "refine: auto, dense_schur, sparse_schur, iterative_schur, "
              "sparse_normal_cholesky, dense_qr");
DEFINE_int32(threads, kDefaults.threads, "refine: threads for Ceres");
DEFINE_int32(max_iterations, kDefaults.max_iterations,
             "refine: solver iterations at most (track: per frame)");
DEFINE_bool(covariance, kDefaults.covariance, "refine: compute the 1-sigma uncertainties");

namespace groundcal::cli {
namespace {

// A sigma given as a number or as "none" (no prior).
double ParseSigma(const std::string& value, const char* flag) {
  if (value == "none" || value == "inf") return kNoPrior;
  if (const std::optional<double> v = ParseNumber(value)) return *v;
  throw InputError(std::string("--") + flag + ": '" + value + "' is not a number or none");
}

int RunRefine() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_out, "out");
  RefuseOutputOverInput({{"--dataset", FLAGS_dataset}}, {{"--out", FLAGS_out}});
  const RefineOptions options = RefineOptionsFromFlags();
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const Result result = RefineOrFailedFrames(dataset, options, FLAGS_dataset);
  WriteResultFile(result, FLAGS_out);
  if (const int code = ReportRejectedFrames(dataset, result); code >= 0) return code;
  LOG(INFO) << "refined " << result.summary.ok << " of " << result.summary.frames << " frames ("
            << RefineModelName(options.model) << " model, " << result.summary.failed
            << " failed) in " << result.summary.seconds << " s -> " << FLAGS_out;
  if (result.mount) {
    const GroundPose& m = *result.mount;
    LOG(INFO) << "mount: yaw " << m.yaw << " pitch " << m.pitch << " roll " << m.roll
              << " deg, height " << m.height << " lateral " << m.lateral << " m";
  }
  return result.summary.failed > 0 ? kExitFramesFailed : kExitOk;
}

}  // namespace

std::optional<double> ParseNumber(const std::string& text) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

std::vector<double> ParseNumbers(const std::string& text, const char* flag) {
  std::vector<double> values;
  std::stringstream in(text);
  for (std::string v; std::getline(in, v, ',');) {
    const std::optional<double> number = ParseNumber(v);
    if (!number) throw InputError(std::string("--") + flag + ": '" + v + "' is not a number");
    values.push_back(*number);
  }
  return values;
}

// Refine(), or, when the refinement cannot run on this dataset (DegenerateError: Ceres failed), a
// result in which every frame failed for that reason, as `solve` writes its failed frames, so
// that both exit 1 on such a dataset. (A dataset where the closed form seeds no frame gives
// Refine's own result of failed frames.)
Result RefineOrFailedFrames(const Dataset& dataset, const RefineOptions& options,
                            const std::string& source) {
  try {
    Result result = Refine(dataset, options, source);
    WarnAboutFailedFrames(result);
    return result;
  } catch (const DegenerateError& e) {
    LOG(WARNING) << "every frame failed: " << e.what();
    Result result;
    result.dataset = source;
    result.method = "refined";
    for (const Frame& frame : dataset.frames) {
      FrameResult f;
      f.id = frame.id;
      f.error = e.what();
      result.frames.push_back(std::move(f));
    }
    result.UpdateCounts();
    return result;
  }
}

std::vector<VerbDefault> RefineDefaultsOf(const RefineOptions& options) {
  const auto theirs = RefineFlagTexts(kDefaults);
  const auto ours = RefineFlagTexts(options);
  std::vector<VerbDefault> defaults;
  for (std::size_t k = 0; k < ours.size(); ++k) {
    if (ours[k].second != theirs[k].second) defaults.push_back({ours[k].first, ours[k].second, ""});
  }
  return defaults;
}

const std::vector<const char*>& RefineFlags() {
  static const std::vector<const char*> flags = {"model",
                                                 "loss",
                                                 "loss_scale",
                                                 "pixel_sigma",
                                                 "estimate_offsets",
                                                 "free_intrinsics",
                                                 "temporal_sigma",
                                                 "body_pitch_sigma",
                                                 "body_roll_sigma",
                                                 "body_heave_sigma",
                                                 "heading_sigma",
                                                 "lateral_sigma",
                                                 "linear_solver",
                                                 "threads",
                                                 "max_iterations",
                                                 "covariance"};
  return flags;
}

RefineOptions RefineOptionsFromFlags() {
  RefineOptions options;
  options.model = ParseRefineModel(FLAGS_model);
  options.loss = ParseLossType(FLAGS_loss);
  options.loss_scale = FLAGS_loss_scale;
  options.pixel_sigma = FLAGS_pixel_sigma;
  options.estimate_offsets = FLAGS_estimate_offsets;
  std::vector<std::string> intrinsics;
  std::stringstream list(FLAGS_free_intrinsics);
  for (std::string name; std::getline(list, name, ',');) intrinsics.push_back(name);
  // "" frees none; a list with an empty name in it (",", "fx,") is a mistake, not "none".
  if (!FLAGS_free_intrinsics.empty() &&
      (FLAGS_free_intrinsics.back() == ',' ||
       std::find(intrinsics.begin(), intrinsics.end(), "") != intrinsics.end())) {
    throw InputError("--free_intrinsics: '" + FLAGS_free_intrinsics +
                     "' has an empty name: give some of fx, fy, cx, cy, comma-separated");
  }
  options.SetFreeIntrinsics(intrinsics, "--free_intrinsics");
  options.temporal_sigma.fill(0.0);  // empty: none
  if (!FLAGS_temporal_sigma.empty()) {
    std::stringstream in(FLAGS_temporal_sigma);
    int k = 0;
    for (std::string v; std::getline(in, v, ',');) {
      if (k == 5) throw InputError("--temporal_sigma: give five numbers");
      options.temporal_sigma[k++] = ParseSigma(v, "temporal_sigma");
    }
    if (k != 5) throw InputError("--temporal_sigma: give five numbers");
  }
  options.body_pitch_sigma = FLAGS_body_pitch_sigma;
  options.body_roll_sigma = FLAGS_body_roll_sigma;
  options.body_heave_sigma = FLAGS_body_heave_sigma;
  options.heading_sigma = ParseSigma(FLAGS_heading_sigma, "heading_sigma");
  options.lateral_sigma = ParseSigma(FLAGS_lateral_sigma, "lateral_sigma");
  options.linear_solver = ParseLinearSolver(FLAGS_linear_solver);
  options.threads = FLAGS_threads;
  options.max_iterations = FLAGS_max_iterations;
  options.covariance = FLAGS_covariance;
  options.Check();
  return options;
}

const Verb& RefineVerb() {
  static const Verb verb = [] {
    Verb v = {
        "refine",
        "groundcal refine --dataset D --out R [--model per_frame|mount] [--loss cauchy "
        "--loss-scale 1.0] ...",
        "groundcal refine --dataset datasets/examples/undulating_road.json --out road-refined.json "
        "--model mount "
        "--loss cauchy --heading-sigma 1 --lateral-sigma 0.3",
        {"dataset", "out"},
        &RunRefine};
    v.flags.insert(v.flags.end(), RefineFlags().begin(), RefineFlags().end());
    return v;
  }();
  return verb;
}

}  // namespace groundcal::cli
