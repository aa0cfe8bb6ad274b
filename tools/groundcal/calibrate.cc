// groundcal calibrate: a recording to a calibration in one command. detect, the closed form and
// the refinement (the mount model with a Cauchy loss unless told otherwise), written into one
// folder that appears whole (OutputFolder): dataset.json, closed_form.json, refined.json and
// calibration.yaml (calibration_file.h); then overlays/ and bev/, the pictures (views.h), and
// report.html, report.md and plots/ (report.cc), each folder whole.
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli.h"
#include "groundcal/calibration_file.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/model_check.h"
#include "groundcal/output_file.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "groundcal/target.h"

DECLARE_string(debug_dir);
DECLARE_string(target);

namespace groundcal::cli {
namespace {

constexpr const char* kOutputs[] = {"dataset.json", "closed_form.json", "refined.json",
                                    "calibration.yaml"};

// "N x reason" for each distinct reason of the refused frames, the commonest first.
std::string ReasonsCounted(const Dataset& dataset, const Result* refined) {
  std::map<std::string, int> count;
  for (const Frame& f : dataset.frames) {
    if (f.rejected) ++count[*f.rejected];
  }
  if (refined) {
    for (const FrameResult& f : refined->frames) {
      if (!f.ok) ++count[f.error];
    }
  }
  std::vector<std::pair<int, std::string>> sorted;
  for (const auto& [reason, n] : count) sorted.emplace_back(-n, reason);
  std::sort(sorted.begin(), sorted.end());
  std::string text;
  for (const auto& [n, reason] : sorted) text += "  " + std::to_string(-n) + " x " + reason + "\n";
  return text;
}

std::string Text(const Dataset& dataset) {
  std::ostringstream out;
  WriteDataset(dataset, out);
  return out.str();
}

std::string Text(const Result& result) {
  std::ostringstream out;
  WriteResult(result, out);
  return out.str();
}

// "pitch -6.004 ± 0.053 deg": the sigma to two significant digits (at least `digits` decimals),
// the value to as many decimals.
std::string Number(PoseParameter parameter, double value, std::optional<double> sigma, int digits) {
  char text[128];
  digits = DecimalsFor(sigma, digits);
  const char* name = PoseParameterName(parameter);
  const char* unit = PoseParameterUnit(parameter);
  if (sigma) {
    std::snprintf(text, sizeof text, "%s %.*f ± %.*f %s", name, digits, value, digits, *sigma,
                  unit);
  } else {
    std::snprintf(text, sizeof text, "%s %.*f %s (not observed: held at its seed)", name, digits,
                  value, unit);
  }
  return text;
}

}  // namespace

Calibration CalibrationOfRun(const Dataset& dataset, const Result& refined,
                             const CameraIntrinsics& camera) {
  Calibration c = groundcal::CalibrationFromResult(dataset, refined, camera);
  c.version = GROUNDCAL_VERSION;
  c.command_line = CommandLine();
  return c;
}

namespace {

// The wall time of each step, for the log (and benchmarks/calibrate_speed.sh).
class StepTimes {
 public:
  void Done(const char* step) {
    const Clock::time_point now = Clock::now();
    text_ += std::string(step) + " " + Seconds(now - last_) + ", ";
    last_ = now;
  }
  std::string Text() const { return text_ + "total " + Seconds(Clock::now() - start_); }

 private:
  using Clock = std::chrono::steady_clock;
  static std::string Seconds(Clock::duration d) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3f s", std::chrono::duration<double>(d).count());
    return text;
  }
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_ = start_;
  std::string text_;
};

int RunCalibrate() {
  DetectImagePaths();
  RequireFlag(FLAGS_out, "out");
  std::vector<FlagPath> outputs = {{"--out", FLAGS_out}};
  for (const char* name : kOutputs) outputs.push_back({"--out", FLAGS_out + "/" + name});
  RefuseOutputOverInput(DetectInputs(), outputs);
  RefineOptions options = RefineOptionsFromFlags();
  // A calibration's defaults (CalibrationDefaults) where a flag does not say otherwise; the model
  // the target's (CalibrationModel: per_frame for a chessboard, held by hand).
  const RefineOptions defaults = CalibrationDefaults();
  std::string model_choice;
  if (!FlagIsSet("model")) {
    const Target target = ReadTargetFile(FLAGS_target);
    options.model = CalibrationModel(target);
    model_choice = CalibrationModelChoice(target, "--model mount");
  }
  if (!FlagIsSet("loss")) options.loss = defaults.loss;
  if (!FlagIsSet("threads")) options.threads = defaults.threads;
  options.Check();
  const ViewOptions views = ViewOptionsFromFlags();

  OutputFolder folder(FLAGS_out);
  std::optional<OutputFolder> debug;
  if (!FLAGS_debug_dir.empty()) debug.emplace(FLAGS_debug_dir);
  // Everything the run writes against the inputs and the other outputs, before it writes: the
  // folder's files, then each frame's debug file as it comes, then the pictures (which could
  // be the images).
  OutputCheck written(DetectInputs());
  for (const char* name : kOutputs) written.Claim({"--out", folder.PathOf(name)});
  for (const char* name : {"report.html", "report.md", "plots/pose.png", "plots/residuals.png"}) {
    written.Claim({"--out", folder.PathOf(name)});
  }
  CameraIntrinsics camera;
  StepTimes times;
  const Dataset dataset = DetectFromFlags(FLAGS_out, debug ? &*debug : nullptr, &camera, &written);
  written.AddInputs(ImageFilesOf(dataset, FLAGS_out));
  for (const Frame& f : dataset.frames) {
    written.Claim({"--out", folder.PathOf("overlays/" + f.id + ".png")});
    written.Claim({"--out", folder.PathOf("bev/" + f.id + ".png")});
  }
  times.Done("detect");
  folder.Write("dataset.json", Text(dataset));
  const std::string source = folder.PathOf("dataset.json");
  std::size_t detected = 0;
  for (const Frame& f : dataset.frames) detected += f.rejected ? 0 : 1;
  if (detected == 0) {
    folder.Commit();
    if (debug) debug->Commit();
    std::cerr << "groundcal calibrate: no calibration: all " << dataset.frames.size()
              << " frames refused (the detections: " << source << "):\n"
              << ReasonsCounted(dataset, nullptr);
    return kExitFramesFailed;
  }

  // Measured offsets refined under their prior, unless the flag says.
  if (!FlagIsSet("estimate_offsets")) options.estimate_offsets = OffsetsMeasured(dataset);
  options.Check();
  const Result closed_form = SolveDataset(dataset, ClosedFormOptions{}, source);
  folder.Write("closed_form.json", Text(closed_form));
  times.Done("closed form");
  const Result refined = RefineOrFailedFrames(dataset, options, source);
  folder.Write("refined.json", Text(refined));
  times.Done("refine");
  if (refined.summary.ok == 0) {
    folder.Commit();
    if (debug) debug->Commit();
    std::cerr << "groundcal calibrate: no calibration: no frame could be refined (" << source
              << "):\n"
              << ReasonsCounted(dataset, &refined);
    return kExitFramesFailed;
  }

  // The answer checked against what the frames show (CheckModel): not an answer when the model
  // does not explain them.
  const ModelCheck check = CheckModel(dataset, refined, options, "--model per_frame");
  times.Done("check");
  Calibration c = CalibrationOfRun(dataset, refined, camera);
  c.checked = true;
  c.per_frame_rms_px = check.per_frame_rms_px;
  c.problem = check.problem;
  c.model_choice = model_choice;
  if (!model_choice.empty()) std::cerr << "groundcal calibrate: " << model_choice << "\n";
  if (!check.fits) std::cerr << "groundcal calibrate: not an answer: " << check.problem << "\n";
  folder.Write("calibration.yaml", CalibrationYaml(c));
  folder.Commit();
  if (debug) debug->Commit();
  // The pictures, each folder whole, once the calibration is in place.
  const int overlays = WriteViews(dataset, folder.PathOf("dataset.json"), refined,
                                  folder.PathOf("overlays"), ViewKind::kOverlay, views);
  const int bevs = WriteViews(dataset, folder.PathOf("dataset.json"), refined, folder.PathOf("bev"),
                              ViewKind::kBirdsEye, views);
  times.Done("pictures");
  WriteReport(dataset, folder.PathOf("dataset.json"), refined, folder.PathOf("refined.json"), c,
              FLAGS_out, /*views_written=*/true, views);
  times.Done("report");
  LOG(INFO) << "calibrate took " << times.Text();

  std::cout << "camera to ground (" << c.pose_from << ", 1 sigma"
            << (check.fits ? "" : "; not an answer: the model does not fit the frames") << "):\n";
  for (const PoseParameter p : kAllPoseParameters) {
    std::cout << "  " << Number(p, Get(c.pose, p), SigmaOf(c, p), IsAngle(p) ? 3 : 4) << "\n";
  }
  if (!c.unobservable.empty()) std::cout << HeldAtSeedSentence(c.unobservable) << "\n";
  std::cout << "frames: " << c.used.size() << " of " << c.frames << " used, " << c.refused.size()
            << " refused";
  if (c.rms_px) std::printf("; residual RMS %.2f px", *c.rms_px);
  std::cout << "\n-> " << folder.PathOf("calibration.yaml");
  if (overlays + bevs > 0) {
    std::cout << "; " << overlays << " overlays in " << folder.PathOf("overlays") << ", " << bevs
              << " bird's-eye views in " << folder.PathOf("bev");
  }
  std::cout << "\nreport: " << folder.PathOf("report.html") << std::endl;
  if (!check.fits) {
    // Said again last, where the eye falls when the run ends.
    std::cerr << "groundcal calibrate: no calibration: " << check.problem << "\n";
    return kExitFramesFailed;
  }
  if (!c.refused.empty()) {
    std::cerr << "refused frames, by reason:\n" << ReasonsCounted(dataset, &refined);
    return kExitFramesFailed;
  }
  return kExitOk;
}

}  // namespace

const std::vector<VerbDefault>& CalibrateDefaults() {
  static const std::vector<VerbDefault> defaults = [] {
    // A calibration's refinement (CalibrationDefaults: the mount model, a Cauchy loss, every
    // core) where it is not refine's; a default that the input decides says how in its note.
    std::vector<VerbDefault> d = RefineDefaultsOf(CalibrationDefaults());
    for (VerbDefault& row : d) {
      if (row.flag == "threads") row.note = "every core";
      if (row.flag == "model") {  // CalibrationModel: the target decides
        row.value.clear();
        row.note =
            "mount; per_frame for a chessboard target, whose board is held by hand or "
            "moved between photographs";
      }
    }
    d.push_back({"estimate_offsets", "",
                 "true when a line set of the target has an offset_sigma > 0, else false"});
    d.insert(d.end(), DetectDefaults().begin(), DetectDefaults().end());
    d.insert(d.end(), ViewDefaults().begin(), ViewDefaults().end());
    return d;
  }();
  return defaults;
}

const Verb& CalibrateVerb() {
  static const Verb verb = [] {
    Verb v = {
        "calibrate",
        "groundcal calibrate --images PATH... --camera CAM --target T --out DIR "
        "[detect's flags] [refine's flags: --model mount (default; per_frame for a chessboard) | "
        "per_frame, ...]",
        "groundcal calibrate --images '/usr/share/doc/opencv-doc/examples/data/left0[1-9].jpg' "
        "--camera /usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml "
        "--target tests/data/targets/opencv-left-chessboard.json --out left-calibration "
        "--model per_frame",
        {"images", "camera", "target", "out", "every", "start", "end", "debug_dir",
         "whole_image_every", "quiet"},
        &RunCalibrate,
        "images"};
    v.flags.insert(v.flags.end(), RefineFlags().begin(), RefineFlags().end());
    v.flags.insert(v.flags.end(), ViewFlags().begin(), ViewFlags().end());
    v.defaults = CalibrateDefaults();
    return v;
  }();
  return verb;
}

}  // namespace groundcal::cli
