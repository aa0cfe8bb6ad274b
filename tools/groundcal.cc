// The groundcal command line: simulate, solve, refine, evaluate.
//
//   groundcal simulate --scenario S --out D
//   groundcal solve    --dataset D --out R [--situation auto|a|b|c|d|e] [--multi-set all|best]
//   groundcal refine   --dataset D --out R [--model per_frame|mount] [--loss cauchy ...]
//   groundcal evaluate --dataset D --result R [--csv] [--poses]
//
// Exit codes: 0 success, 1 some frames could not be solved, 2 bad input or usage.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/baselines.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/metrics.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "groundcal/simulator.h"

DEFINE_string(scenario, "", "simulate: the scenario file (JSON, see datasets/README.md)");
DEFINE_string(dataset, "", "the dataset file (JSON, dataset-format.md)");
DEFINE_string(out, "",
              "where to write: a dataset (simulate), a result (solve, refine), a directory "
              "(compare)");
DEFINE_string(result, "", "evaluate: the result file to compare with the dataset's truth");
DEFINE_string(situation, "auto",
              "solve: the paper's situation: auto, a (3 lines + vanishing point), b (3 lines), "
              "c (2 lines + vanishing point, known lateral), d (2 lines, known lateral), "
              "e (six ground points)");
DEFINE_string(multi_set, "all",
              "solve: several line sets in one frame: all (together) or best (the "
              "best-conditioned set's rotation)");
DEFINE_bool(reject_outliers, false,
            "solve: fit each image line by consensus, leaving gross outliers out");
DEFINE_double(outlier_threshold, 2.0,
              "solve: distance (px) within which a point supports a line when rejecting "
              "outliers");
DEFINE_string(model, "per_frame",
              "refine: parameter model: per_frame (a pose per frame) or mount (one static "
              "mount + per-frame body motion)");
DEFINE_string(loss, "trivial", "refine: robust loss: trivial, huber, cauchy, soft_l1");
DEFINE_double(loss_scale, 1.0, "refine: scale of the robust loss, px");
DEFINE_double(pixel_sigma, 0.0,
              "refine: pixel noise sigma, px (0: estimated from the data); scales the sigma");
DEFINE_bool(estimate_offsets, false,
            "refine: free the line offsets (line 0 of each set held), with a prior of "
            "offset_sigma on each neighbouring difference");
DEFINE_string(free_intrinsics, "", "refine: intrinsics to refine, e.g. fx,fy or fx,fy,cx,cy");
DEFINE_string(temporal_sigma, "",
              "refine: random-walk smoothness between frames, five numbers per sqrt(s): "
              "yaw,pitch,roll (deg),height,lateral (m); 0 switches one off; empty: none");
DEFINE_double(body_pitch_sigma, 1.0,
              "refine --model mount: prior sigma of body pitch, deg (0: held at 0)");
DEFINE_double(body_roll_sigma, 1.0,
              "refine --model mount: prior sigma of body roll, deg (0: held at 0)");
DEFINE_double(body_heave_sigma, 0.03,
              "refine --model mount: prior sigma of body heave, m (0: held at 0)");
DEFINE_string(heading_sigma, "none",
              "refine --model mount: prior sigma of heading wander, deg, or none (no prior: "
              "the mount yaw is then held at its seed, not observable)");
DEFINE_string(lateral_sigma, "none",
              "refine --model mount: prior sigma of lateral wander, m, or none (no prior: the "
              "mount lateral is then held at its seed, not observable)");
DEFINE_string(linear_solver, "auto",
              "refine: auto, dense_schur, sparse_schur, iterative_schur, "
              "sparse_normal_cholesky, dense_qr");
DEFINE_int32(threads, 1, "refine: threads for Ceres");
DEFINE_int32(max_iterations, 100, "refine: solver iterations at most");
DEFINE_bool(covariance, true, "refine: compute the 1-sigma uncertainties");
DEFINE_string(methods, "closed_form,refined,opencv_static,opencv_pnp",
              "compare: the methods, comma-separated: closed_form, refined, opencv_static, "
              "opencv_pnp (= opencv_pnp_ippe, opencv_pnp_iterative, opencv_pnp_sqpnp)");
DEFINE_bool(csv, false, "evaluate: print CSV instead of a table");
DEFINE_bool(poses, false,
            "evaluate: print each frame's estimate next to its truth, then the error summary");
DEFINE_double(ground_near, 2.0, "evaluate: nearest ground point ahead of the camera, m");
DEFINE_double(ground_far, 20.0, "evaluate: farthest ground point ahead of the camera, m");

namespace groundcal {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitFramesFailed = 1;
constexpr int kExitBadInput = 2;

struct Verb {
  const char* name;
  const char* usage;
  const char* example;
  std::vector<const char*> flags;
  int (*run)();
};

// The reasons of the first failed frames, on stderr.
void WarnAboutFailedFrames(const Result& result) {
  int shown = 0;
  for (const FrameResult& f : result.frames) {
    if (!f.ok && shown++ < 10) LOG(WARNING) << f.error;
  }
  if (shown > 10) LOG(WARNING) << "... and " << shown - 10 << " more frames failed";
}

void RequireFlag(const std::string& value, const char* flag) {
  if (value.empty()) throw InputError(std::string("--") + flag + " is required");
}

int RunSimulate() {
  RequireFlag(FLAGS_scenario, "scenario");
  RequireFlag(FLAGS_out, "out");
  const Scenario scenario = ReadScenarioFile(FLAGS_scenario);
  const Dataset dataset = Simulate(scenario);
  WriteDatasetFile(dataset, FLAGS_out);
  LOG(INFO) << "simulated " << dataset.frames.size() << " frames from " << FLAGS_scenario << " -> "
            << FLAGS_out;
  return kExitOk;
}

int RunSolve() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_out, "out");
  ClosedFormOptions options;
  options.situation = ParseSituation(FLAGS_situation);
  options.multi_set = ParseMultiSetMode(FLAGS_multi_set);
  options.reject_outliers = FLAGS_reject_outliers;
  options.outlier_threshold = FLAGS_outlier_threshold;
  options.Check();
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const Result result = SolveDataset(dataset, options, FLAGS_dataset);
  WriteResultFile(result, FLAGS_out);
  WarnAboutFailedFrames(result);
  LOG(INFO) << "solved " << result.summary.ok << " of " << result.summary.frames
            << " frames in closed form (" << result.summary.failed << " failed) in "
            << result.summary.seconds << " s -> " << FLAGS_out;
  return result.summary.failed > 0 ? kExitFramesFailed : kExitOk;
}

// A sigma given as a number or as "none" (no prior).
double ParseSigma(const std::string& value, const char* flag) {
  if (value == "none" || value == "inf") return kNoPrior;
  try {
    size_t used = 0;
    const double v = std::stod(value, &used);
    if (used == value.size()) return v;
  } catch (const std::exception&) {
  }
  throw InputError(std::string("--") + flag + ": '" + value + "' is not a number or none");
}

RefineOptions RefineOptionsFromFlags() {
  RefineOptions options;
  options.model = ParseRefineModel(FLAGS_model);
  options.loss = ParseLossType(FLAGS_loss);
  options.loss_scale = FLAGS_loss_scale;
  options.pixel_sigma = FLAGS_pixel_sigma;
  options.estimate_offsets = FLAGS_estimate_offsets;
  std::stringstream intrinsics(FLAGS_free_intrinsics);
  for (std::string name; std::getline(intrinsics, name, ',');) {
    if (name == "fx")
      options.free_fx = true;
    else if (name == "fy")
      options.free_fy = true;
    else if (name == "cx")
      options.free_cx = true;
    else if (name == "cy")
      options.free_cy = true;
    else if (!name.empty()) {
      throw InputError("--free_intrinsics: '" + name + "' is not one of fx, fy, cx, cy");
    }
  }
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

int RunRefine() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_out, "out");
  const RefineOptions options = RefineOptionsFromFlags();
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const Result result = Refine(dataset, options, FLAGS_dataset);
  WriteResultFile(result, FLAGS_out);
  WarnAboutFailedFrames(result);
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

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// A ground error that is NaN (the estimate does not bring every point back to the ground) as
// an empty CSV field or a dash.
std::string OrEmpty(double v) {
  if (!std::isfinite(v)) return "";
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}
std::string OrDash(double v, int digits) { return std::isfinite(v) ? Fixed(v, digits) : "-"; }

// One frame's estimate against its truth.
struct EvalRow {
  std::string id, method, status;
  GroundPose estimate, truth;
  PoseError e;
  double ground_rms = 0.0, ground_far = 0.0;
};

// Rows: one per frame and estimate (the method's pose, and a refinement's closed-form seed).
// Frames without truth are counted in `without_truth`.
std::vector<EvalRow> EvaluateRows(const Dataset& dataset, const Result& result,
                                  const GroundPointOptions& gp, const std::string& result_name,
                                  int* without_truth) {
  std::map<std::string, const Frame*> by_id;
  for (const Frame& f : dataset.frames) by_id[f.id] = &f;
  std::vector<EvalRow> rows;
  for (const FrameResult& fr : result.frames) {
    const auto it = by_id.find(fr.id);
    if (it == by_id.end()) {
      throw InputError(result_name + ": frame " + fr.id + " is not in the dataset");
    }
    if (!it->second->truth) {
      ++*without_truth;
      continue;
    }
    const GroundPose& truth = *it->second->truth;
    if (!fr.ok) {
      EvalRow row;
      row.id = fr.id;
      row.method = result.method;
      row.status = "error";
      rows.push_back(row);
      continue;
    }
    std::vector<std::pair<std::string, const GroundPose*>> estimates;
    if (fr.pose_closed_form) estimates.push_back({"closed_form", &*fr.pose_closed_form});
    estimates.push_back({result.method, &fr.pose});
    for (const auto& [method, pose] : estimates) {
      EvalRow row;
      row.id = fr.id;
      row.method = method;
      row.status = "ok";
      row.estimate = *pose;
      row.truth = truth;
      row.e = PoseDifference(*pose, truth);
      const auto points = GroundPointErrors(dataset.camera.K(), truth, *pose, dataset.camera_x, gp);
      // Only when the estimate brings every point back to the ground (a pitch error can put a
      // far one beyond its horizon); NaN otherwise, left out of the statistics.
      double sum = 0.0;
      bool all = !points.empty();
      for (const auto& p : points) {
        all = all && p.ok;
        sum += p.error * p.error;
      }
      row.ground_rms = all ? std::sqrt(sum / points.size()) : std::nan("");
      row.ground_far = all ? points.back().error : std::nan("");
      rows.push_back(row);
    }
  }
  return rows;
}

// Error statistics of one parameter of one method.
struct SummaryLine {
  std::string method, parameter;
  int digits = 4;
  ErrorStats stats;
};

// Per method (in the order they first appear) and parameter: yaw, pitch, roll (deg), height,
// lateral (m), and the ground-point errors (RMS over the points of a frame, and at the farthest
// point), over the frames that were solved.
std::vector<SummaryLine> Summarize(const std::vector<EvalRow>& rows) {
  std::vector<std::string> methods;
  for (const EvalRow& r : rows) {
    if (r.status == "ok" && std::find(methods.begin(), methods.end(), r.method) == methods.end()) {
      methods.push_back(r.method);
    }
  }
  struct Parameter {
    const char* name;
    int digits;
    double (*get)(const EvalRow&);
  };
  const Parameter parameters[] = {
      {"yaw", 4, [](const EvalRow& r) { return r.e.yaw; }},
      {"pitch", 4, [](const EvalRow& r) { return r.e.pitch; }},
      {"roll", 4, [](const EvalRow& r) { return r.e.roll; }},
      {"height", 5, [](const EvalRow& r) { return r.e.height; }},
      {"lateral", 5, [](const EvalRow& r) { return r.e.lateral; }},
      {"ground", 4, [](const EvalRow& r) { return r.ground_rms; }},
      {"ground@far", 4, [](const EvalRow& r) { return r.ground_far; }},
  };
  std::vector<SummaryLine> lines;
  for (const std::string& method : methods) {
    for (const Parameter& p : parameters) {
      std::vector<double> v;
      for (const EvalRow& r : rows) {
        if (r.status == "ok" && r.method == method && std::isfinite(p.get(r))) {
          v.push_back(p.get(r));
        }
      }
      lines.push_back({method, p.name, p.digits, ComputeStats(v)});
    }
  }
  return lines;
}

void PrintSummaryTable(const std::vector<SummaryLine>& lines, std::ostream& out) {
  out << std::left << std::setw(15) << "method" << std::setw(11) << "parameter" << std::right
      << std::setw(7) << "frames" << std::setw(12) << "mean" << std::setw(12) << "rms"
      << std::setw(12) << "median" << std::setw(12) << "p95" << std::setw(12) << "max" << '\n';
  for (const SummaryLine& l : lines) {
    const ErrorStats& s = l.stats;
    out << std::left << std::setw(15) << l.method << std::setw(11) << l.parameter << std::right
        << std::setw(7) << s.count << std::setw(12) << Fixed(s.mean, l.digits) << std::setw(12)
        << Fixed(s.rms, l.digits) << std::setw(12) << Fixed(s.median, l.digits) << std::setw(12)
        << Fixed(s.p95, l.digits) << std::setw(12) << Fixed(s.max, l.digits) << '\n';
  }
}

GroundPointOptions GroundPointsFromFlags() {
  if (!(FLAGS_ground_near > 0.0 && FLAGS_ground_far > FLAGS_ground_near)) {
    throw InputError("--ground_near and --ground_far must satisfy 0 < near < far");
  }
  GroundPointOptions gp;
  gp.x_near = FLAGS_ground_near;
  gp.x_far = FLAGS_ground_far;
  return gp;
}

int RunEvaluate() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_result, "result");
  const GroundPointOptions gp = GroundPointsFromFlags();
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const Result result = ReadResultFile(FLAGS_result);
  int without_truth = 0;
  const std::vector<EvalRow> rows = EvaluateRows(dataset, result, gp, FLAGS_result, &without_truth);
  if (rows.empty()) {
    throw InputError(FLAGS_dataset + ": no frame of the result has a truth pose to compare with");
  }
  std::ostream& out = std::cout;
  if (FLAGS_csv) {
    out << "id,method,status,yaw_deg,pitch_deg,roll_deg,height_m,lateral_m,ground_rms_m,"
           "ground_far_m\n";
    out << std::setprecision(10);
    for (const EvalRow& r : rows) {
      out << r.id << ',' << r.method << ',' << r.status;
      if (r.status == "ok") {
        out << ',' << r.e.yaw << ',' << r.e.pitch << ',' << r.e.roll << ',' << r.e.height << ','
            << r.e.lateral << ',' << OrEmpty(r.ground_rms) << ',' << OrEmpty(r.ground_far) << '\n';
      } else {
        out << ",,,,,,,\n";
      }
    }
    return result.summary.failed > 0 ? kExitFramesFailed : kExitOk;
  }
  if (FLAGS_poses) {
    out << "Estimates next to the truth (estimate / truth): angles in degrees, lengths in "
           "metres.\n\n";
    out << std::left << std::setw(10) << "frame" << std::setw(13) << "method" << std::right;
    for (const char* name : {"yaw", "pitch", "roll", "height", "lateral"}) {
      out << std::setw(20) << name;
    }
    out << '\n';
    for (const EvalRow& r : rows) {
      out << std::left << std::setw(10) << r.id << std::setw(13) << r.method << std::right;
      if (r.status != "ok") {
        out << "  (not solved)\n";
        continue;
      }
      const auto pair = [&](double e, double t, int digits) {
        out << std::setw(20) << (Fixed(e, digits) + " / " + Fixed(t, digits));
      };
      pair(r.estimate.yaw, r.truth.yaw, 3);
      pair(r.estimate.pitch, r.truth.pitch, 3);
      pair(r.estimate.roll, r.truth.roll, 3);
      pair(r.estimate.height, r.truth.height, 4);
      pair(r.estimate.lateral, r.truth.lateral, 4);
      out << '\n';
    }
    out << '\n';
  } else {
    out << "Errors against truth (estimate - truth): angles in degrees, lengths in metres.\n"
        << "ground: back-projection error of " << gp.count << " points from " << gp.x_near << " to "
        << gp.x_far << " m ahead (RMS, and at the farthest visible point).\n\n";
    out << std::left << std::setw(10) << "frame" << std::setw(13) << "method" << std::right
        << std::setw(10) << "yaw" << std::setw(10) << "pitch" << std::setw(10) << "roll"
        << std::setw(11) << "height" << std::setw(11) << "lateral" << std::setw(11) << "ground"
        << std::setw(11) << "ground@far" << '\n';
    for (const EvalRow& r : rows) {
      out << std::left << std::setw(10) << r.id << std::setw(13) << r.method << std::right;
      if (r.status != "ok") {
        out << "  (not solved)\n";
        continue;
      }
      out << std::setw(10) << Fixed(r.e.yaw, 4) << std::setw(10) << Fixed(r.e.pitch, 4)
          << std::setw(10) << Fixed(r.e.roll, 4) << std::setw(11) << Fixed(r.e.height, 5)
          << std::setw(11) << Fixed(r.e.lateral, 5) << std::setw(11) << OrDash(r.ground_rms, 4)
          << std::setw(11) << OrDash(r.ground_far, 4) << '\n';
    }
  }
  out << "\nSummary over " << result.summary.ok << " solved frames of " << result.summary.frames
      << " (" << result.summary.failed << " failed";
  if (without_truth > 0) out << ", " << without_truth << " without truth";
  out << ")\n";
  PrintSummaryTable(Summarize(rows), out);
  return result.summary.failed > 0 ? kExitFramesFailed : kExitOk;
}

// The methods `compare` knows, in the order of its default list.
const char* const kCompareMethods[] = {"closed_form",     "refined",         "opencv_static",
                                       "opencv_pnp",      "opencv_pnp_ippe", "opencv_pnp_iterative",
                                       "opencv_pnp_sqpnp"};

int RunCompare() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_out, "out");
  const GroundPointOptions gp = GroundPointsFromFlags();
  std::vector<std::string> methods;
  std::stringstream list(FLAGS_methods);
  for (std::string m; std::getline(list, m, ',');) {
    if (m.empty()) continue;
    if (std::find(std::begin(kCompareMethods), std::end(kCompareMethods), m) ==
        std::end(kCompareMethods)) {
      throw InputError("--methods: '" + m +
                       "' is not one of closed_form, refined, opencv_static, opencv_pnp, "
                       "opencv_pnp_ippe, opencv_pnp_iterative, opencv_pnp_sqpnp");
    }
    if (m == "opencv_pnp") {
      for (const char* p : {"opencv_pnp_ippe", "opencv_pnp_iterative", "opencv_pnp_sqpnp"}) {
        methods.push_back(p);
      }
    } else {
      methods.push_back(m);
    }
  }
  if (methods.empty()) throw InputError("--methods: name at least one method");
  const bool explicit_methods = !gflags::GetCommandLineFlagInfoOrDie("methods").is_default;
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const RefineOptions refine = RefineOptionsFromFlags();
  std::error_code error;
  std::filesystem::create_directories(FLAGS_out, error);
  if (error) throw InputError("--out: cannot create " + FLAGS_out + ": " + error.message());

  std::vector<EvalRow> rows;
  std::vector<std::string> notes;
  bool any_failed = false;
  for (const std::string& method : methods) {
    Result result;
    if (method == "closed_form") {
      result = SolveDataset(dataset, ClosedFormOptions(), FLAGS_dataset);
    } else if (method == "refined") {
      result = Refine(dataset, refine, FLAGS_dataset);
    } else if (method == "opencv_static") {
      if (!dataset.checkerboard) {
        if (explicit_methods) {
          throw InputError(FLAGS_dataset +
                           ": checkerboard: the dataset has no checkerboard session, which "
                           "opencv_static needs");
        }
        notes.push_back("opencv_static: skipped, the dataset has no checkerboard session");
        continue;
      }
      result = SolveOpenCvStatic(dataset, OpenCvStaticOptions(), FLAGS_dataset);
    } else {
      const bool any_points = std::any_of(dataset.frames.begin(), dataset.frames.end(),
                                          [](const Frame& f) { return !f.ground_points.empty(); });
      if (!any_points && !explicit_methods) {
        notes.push_back(method + ": skipped, no frame has ground points");
        continue;
      }
      OpenCvPnpOptions pnp;
      pnp.method = ParsePnpMethod(method.substr(std::string("opencv_pnp_").size()));
      result = SolveOpenCvPnp(dataset, pnp, FLAGS_dataset);
    }
    const std::string path = FLAGS_out + "/" + method + ".json";
    WriteResultFile(result, path);
    WarnAboutFailedFrames(result);
    any_failed = any_failed || result.summary.failed > 0;
    LOG(INFO) << method << ": " << result.summary.ok << " of " << result.summary.frames
              << " frames in " << result.summary.seconds << " s -> " << path;
    int without_truth = 0;
    std::vector<EvalRow> method_rows = EvaluateRows(dataset, result, gp, path, &without_truth);
    // A refinement's closed-form seed is the closed_form method's business.
    for (EvalRow& r : method_rows) {
      if (r.method == result.method) rows.push_back(r);
    }
  }
  const std::vector<SummaryLine> lines = Summarize(rows);
  if (lines.empty()) {
    throw InputError(FLAGS_dataset + ": no frame has a truth pose, so nothing can be compared");
  }
  // CSV: one line per method and parameter.
  std::ofstream csv(FLAGS_out + "/comparison.csv");
  csv << "method,parameter,unit,frames,mean,rms,median,p95,max\n" << std::setprecision(10);
  for (const SummaryLine& l : lines) {
    const bool angle = l.parameter == "yaw" || l.parameter == "pitch" || l.parameter == "roll";
    csv << l.method << ',' << l.parameter << ',' << (angle ? "deg" : "m") << ',' << l.stats.count
        << ',' << l.stats.mean << ',' << l.stats.rms << ',' << l.stats.median << ',' << l.stats.p95
        << ',' << l.stats.max << '\n';
  }
  // Markdown: the same table.
  std::ofstream md(FLAGS_out + "/comparison.md");
  md << "# Comparison on " << FLAGS_dataset << "\n\n"
     << "Errors against truth (estimate - truth): angles in degrees, lengths in metres; mean of "
        "the signed errors, RMS, median, 95th percentile and maximum of their absolute values. "
        "ground: back-projection error of "
     << gp.count << " ground points from " << gp.x_near << " to " << gp.x_far
     << " m ahead of the camera (RMS per frame; ground@far: the farthest visible point).\n\n"
     << "| method | parameter | frames | mean | RMS | median | p95 | max |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const SummaryLine& l : lines) {
    md << "| " << l.method << " | " << l.parameter << " | " << l.stats.count << " | "
       << Fixed(l.stats.mean, l.digits) << " | " << Fixed(l.stats.rms, l.digits) << " | "
       << Fixed(l.stats.median, l.digits) << " | " << Fixed(l.stats.p95, l.digits) << " | "
       << Fixed(l.stats.max, l.digits) << " |\n";
  }
  for (const std::string& n : notes) md << "\n- " << n;
  if (!notes.empty()) md << '\n';
  if (!csv || !md) throw Error("cannot write the comparison into " + FLAGS_out);
  PrintSummaryTable(lines, std::cout);
  for (const std::string& n : notes) std::cout << n << '\n';
  return any_failed ? kExitFramesFailed : kExitOk;
}

const std::vector<Verb>& Verbs() {
  static const std::vector<Verb> verbs = {
      {"simulate",
       "groundcal simulate --scenario S --out D",
       "groundcal simulate --scenario datasets/scenarios/paper_track.json --out track.json",
       {"scenario", "out"},
       &RunSimulate},
      {"solve",
       "groundcal solve --dataset D --out R [--situation auto|a|b|c|d|e] [--multi-set all|best] "
       "[--reject-outliers]",
       "groundcal solve --dataset track.json --out track-result.json",
       {"dataset", "out", "situation", "multi_set", "reject_outliers", "outlier_threshold"},
       &RunSolve},
      {"refine",
       "groundcal refine --dataset D --out R [--model per_frame|mount] [--loss cauchy "
       "--loss-scale 1.0] ...",
       "groundcal refine --dataset road.json --out road-refined.json --model mount --loss cauchy",
       {"dataset", "out", "model", "loss", "loss_scale", "pixel_sigma", "estimate_offsets",
        "free_intrinsics", "temporal_sigma", "body_pitch_sigma", "body_roll_sigma",
        "body_heave_sigma", "heading_sigma", "lateral_sigma", "linear_solver", "threads",
        "max_iterations", "covariance"},
       &RunRefine},
      {"compare",
       "groundcal compare --dataset D [--methods closed_form,refined,opencv_static,opencv_pnp] "
       "--out DIR",
       "groundcal compare --dataset road.json --out road-comparison",
       {"dataset",
        "out",
        "methods",
        "ground_near",
        "ground_far",
        "model",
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
        "covariance"},
       &RunCompare},
      {"evaluate",
       "groundcal evaluate --dataset D --result R [--csv] [--poses]",
       "groundcal evaluate --dataset track.json --result track-result.json",
       {"dataset", "result", "csv", "poses", "ground_near", "ground_far"},
       &RunEvaluate},
  };
  return verbs;
}

void PrintUsage(std::ostream& out) {
  out << "groundcal: calibrate a camera against parallel ground lines.\n\nUsage:\n";
  for (const Verb& v : Verbs()) out << "  " << v.usage << '\n';
  out << "\nRun `groundcal VERB --help` for a verb's flags. Exit codes: 0 ok, 1 some frames "
         "failed, 2 bad input or usage.\n";
}

void PrintVerbHelp(const Verb& verb, std::ostream& out) {
  out << "Usage: " << verb.usage << "\nExample: " << verb.example << "\n\nFlags:\n";
  for (const char* flag : verb.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(flag, &info)) continue;
    std::string name = info.name;
    std::replace(name.begin(), name.end(), '_', '-');  // both spellings are accepted
    out << "  --" << name;
    if (info.type != "bool") out << "=" << (info.type == "string" ? "VALUE" : info.type);
    out << "\n      " << info.description;
    if (!info.default_value.empty()) out << " (default: " << info.default_value << ")";
    out << '\n';
  }
}

// gflags names use underscores; accept dashes too (--multi-set), as users will type them.
void DashesToUnderscores(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    char* a = argv[i];
    if (a[0] != '-' || a[1] != '-') continue;
    for (char* c = a + 2; *c != '\0' && *c != '='; ++c) {
      if (*c == '-') *c = '_';
    }
  }
}

}  // namespace
}  // namespace groundcal

int main(int argc, char** argv) {
  using namespace groundcal;
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    PrintUsage(argc < 2 ? std::cerr : std::cout);
    return argc < 2 ? kExitBadInput : kExitOk;
  }
  const std::string verb_name = argv[1];
  const Verb* verb = nullptr;
  for (const Verb& v : Verbs()) {
    if (verb_name == v.name) verb = &v;
  }
  if (verb == nullptr) {
    std::cerr << "groundcal: unknown verb '" << verb_name << "'\n\n";
    PrintUsage(std::cerr);
    return kExitBadInput;
  }
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h" || a == "--helpfull") {
      PrintVerbHelp(*verb, std::cout);
      return kExitOk;
    }
  }
  // Parse the verb's flags (argv[1] is the verb).
  DashesToUnderscores(argc, argv);
  int flag_argc = argc - 1;
  char** flag_argv = argv + 1;
  gflags::SetUsageMessage(verb->usage);
  // Unknown flags are an error (gflags exits with status 1 on them; check ourselves first).
  for (int i = 1; i < flag_argc; ++i) {
    std::string a = flag_argv[i];
    if (a.rfind("--", 0) != 0) {
      std::cerr << "groundcal " << verb->name << ": unexpected argument '" << a << "'\n";
      return kExitBadInput;
    }
    std::string name =
        a.substr(2, a.find('=') == std::string::npos ? std::string::npos : a.find('=') - 2);
    if (name.rfind("no", 0) == 0 &&
        std::find_if(verb->flags.begin(), verb->flags.end(),
                     [&](const char* f) { return name == f; }) == verb->flags.end()) {
      name = name.substr(2);
    }
    const bool known = std::find_if(verb->flags.begin(), verb->flags.end(),
                                    [&](const char* f) { return name == f; }) != verb->flags.end();
    if (!known) {
      std::cerr << "groundcal " << verb->name << ": unknown flag --" << name << " (see groundcal "
                << verb->name << " --help)\n";
      return kExitBadInput;
    }
    gflags::CommandLineFlagInfo info;
    if (gflags::GetCommandLineFlagInfo(name.c_str(), &info) && info.type != "bool" &&
        a.find('=') == std::string::npos) {
      if (i + 1 >= flag_argc) {
        std::cerr << "groundcal " << verb->name << ": --" << name << " needs a value\n";
        return kExitBadInput;
      }
      ++i;
    }
  }
  gflags::ParseCommandLineFlags(&flag_argc, &flag_argv, /*remove_flags=*/true);
  try {
    return verb->run();
  } catch (const InputError& e) {
    std::cerr << "groundcal " << verb->name << ": " << e.what() << '\n';
    return kExitBadInput;
  } catch (const Error& e) {
    std::cerr << "groundcal " << verb->name << ": " << e.what() << '\n';
    return kExitBadInput;
  }
}
