// The paper's Section IV, reproduced: image kinds (a)-(e) on the paper's camera (the
// paper_track scenario: 640x480, f = 480 px, three lines 1.22 m apart), Monte Carlo trials at
// several pixel noise levels, every method on the same data:
//
//   closed_form    the closed form of the kind's situation (SolveDataset)
//   refined        Ceres refinement of each frame (per_frame model, trivial loss)
//   opencv_static  the paper's comparison: cv::calibrateCamera on a checkerboard session of 20
//                  views of a board on the ground, its corners with the same pixel noise, the
//                  reference view's pose (one independent session per trial, shared by the
//                  kinds: a workshop calibration does not depend on the image kind)
//   opencv_pnp_*   cv::solvePnP (IPPE, ITERATIVE, SQPNP) on the six ground points of kind (e),
//                  the only kind with points of known ground position
//
// Output in --out: paper_experiment.csv (error statistics per kind, sigma, method and
// parameter), paper_experiment_ground.csv (the analogue of the paper's Fig. 6: error of 20
// ground points from 2 to 20 m ahead against their X) and paper_experiment.md. The columns are
// documented in benchmarks/README.md.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bench_support.h"
#include "groundcal/baselines.h"
#include "groundcal/closed_form.h"
#include "groundcal/error.h"
#include "groundcal/metrics.h"
#include "groundcal/refine.h"
#include "groundcal/simulator.h"

DEFINE_string(out, "", "output folder (created)");
DEFINE_string(scenario, "", "scenario (default: datasets/scenarios/paper_track.json)");
DEFINE_int32(trials, 100, "trials per kind and noise level (>= 1)");
DEFINE_string(sigmas, "0.25,0.5,1,2", "pixel noise levels, px");
DEFINE_string(kinds, "a,b,c,d,e", "image kinds (situations) to run");
DEFINE_uint64(seed, 1, "base seed; every trial's seed derives from it");

namespace groundcal::bench {
namespace {

// Errors of one method on one kind and noise level, accumulated over the trials.
struct MethodErrors {
  std::string method;
  std::vector<double> values[kPoseParameterCount];  // per pose parameter (Index), signed
  // Per trial whose estimate brings every ground point back to the ground: the RMS over the
  // points, and the error of the farthest. `ground_misses` counts the other trials (a pitch
  // error that puts a far point beyond the estimated horizon).
  std::vector<double> ground_rms, ground_far;
  int ground_misses = 0;
  std::vector<double> x;   // of the ground points (the same in every trial)
  double far_ahead = 0.0;  // the farthest point's distance ahead of the camera, m
  std::vector<double> sum_sq, sum_sq_eq17;
  std::vector<int> count;
  int failed = 0;
  int trials = 0;

  // One trial's estimate (EvaluatePose: the default 20 ground points from 2 to 20 m).
  void Add(const Dataset& dataset, const FrameEvaluation& f) {
    for (const PoseParameter p : kAllPoseParameters) values[Index(p)].push_back(Get(f.error, p));
    const std::vector<GroundPointError>& points = f.ground_points;
    if (x.empty()) {
      for (const GroundPointError& g : points) x.push_back(g.x);
      if (!x.empty()) far_ahead = x.back() - dataset.camera_x;
      sum_sq.assign(x.size(), 0.0);
      sum_sq_eq17.assign(x.size(), 0.0);
      count.assign(x.size(), 0);
    }
    CHECK_EQ(points.size(), x.size()) << "the true pose sees the same ground points every trial";
    for (std::size_t k = 0; k < points.size(); ++k) {
      if (!points[k].ok) continue;
      sum_sq[k] += points[k].error * points[k].error;
      sum_sq_eq17[k] += points[k].paper_eq17 * points[k].paper_eq17;
      ++count[k];
    }
    // NaN when some point is not brought back to the ground.
    if (std::isnan(f.ground_rms)) {
      ++ground_misses;
    } else {
      ground_rms.push_back(f.ground_rms);
      ground_far.push_back(f.ground_far);
    }
  }

  void AddResult(const Dataset& dataset, const Result& result) {
    for (const FrameEvaluation& f : EvaluateTrials(dataset, result)) {
      if (f.ok) {
        Add(dataset, f);
      } else {
        ++failed;
      }
    }
    trials += static_cast<int>(result.frames.size());
  }
};

Scenario LoadScenario() {
  const std::string path =
      FLAGS_scenario.empty() ? SourcePath("datasets/scenarios/paper_track.json") : FLAGS_scenario;
  return ReadScenarioFile(path);
}

// The static calibration of `trials` independent checkerboard sessions at noise sigma.
MethodErrors StaticCalibrations(const Scenario& scenario, double sigma) {
  MethodErrors m;
  m.method = "opencv_static";
  if (!scenario.checkerboard) return m;
  for (int t = 0; t < FLAGS_trials; ++t) {
    Scenario s = scenario;
    s.seed = DeriveSeed(FLAGS_seed, kSeedPaperStatic, SeedIndex(sigma), t);
    s.road = RoadOptions();
    s.drive.frames = 1;
    s.drive.lateral_wander = Wander();
    s.drive.heading_wander = Wander();
    s.observation.markers.clear();
    s.observation.pixel_decimals.reset();
    s.checkerboard->sigma_px = sigma;
    const Simulation sim = SimulateWithMotion(s);
    ++m.trials;
    try {
      const Result r = SolveOpenCvStatic(sim.dataset);
      m.Add(sim.dataset, EvaluatePose(sim.dataset, *sim.dataset.frames[0].truth, r.frames[0].pose));
    } catch (const DegenerateError& e) {
      ++m.failed;
      LOG(WARNING) << "opencv_static, sigma " << sigma << ", trial " << t << ": " << e.what();
    }
  }
  return m;
}

struct KindResults {
  Situation kind;
  double sigma;
  std::vector<MethodErrors> methods;
};

KindResults RunKind(const Scenario& scenario, Situation kind, int kind_index, double sigma,
                    const MethodErrors& opencv_static) {
  TrialOptions trial;
  trial.kind = kind;
  trial.trials = FLAGS_trials;
  trial.sigma_px = sigma;
  trial.seed = DeriveSeed(FLAGS_seed, kSeedPaperKinds, kind_index, SeedIndex(sigma));
  const Simulation sim = SimulateTrials(scenario, trial);
  KindResults out{kind, sigma, {}};

  // Every method's result on the trials, under the result's method name.
  const auto add = [&](const Result& result) {
    MethodErrors m;
    m.method = result.method;
    m.AddResult(sim.dataset, result);
    out.methods.push_back(std::move(m));
  };
  ClosedFormOptions cf;
  cf.situation = kind;
  add(SolveDataset(sim.dataset, cf));
  RefineOptions refine;
  refine.covariance = false;
  add(Refine(sim.dataset, refine));
  if (opencv_static.trials > 0) out.methods.push_back(opencv_static);
  if (kind == Situation::kE) {
    for (PnpMethod method : {PnpMethod::kIppe, PnpMethod::kIterative, PnpMethod::kSqpnp}) {
      OpenCvPnpOptions pnp;
      pnp.method = method;
      add(SolveOpenCvPnp(sim.dataset, pnp));
    }
  }
  return out;
}

double Rms(const std::vector<double>& v) { return ComputeStats(v).rms; }

// The analogue of the paper's Fig. 6 and the tables.
void Write(const std::vector<KindResults>& all, double seconds) {
  const std::string out = FLAGS_out;
  {
    CsvFile csv(out + "/paper_experiment.csv",
                {"kind", "sigma_px", "method", "parameter", "unit", "trials", "solved", "mean",
                 "rms", "median", "p95", "max"});
    for (const KindResults& k : all) {
      for (const MethodErrors& m : k.methods) {
        const auto row = [&](const char* parameter, const char* unit,
                             const std::vector<double>& v) {
          const ErrorStats s = ComputeStats(v);
          csv << SituationName(k.kind) << k.sigma << m.method << parameter << unit << m.trials
              << s.count << s.mean << s.rms << s.median << s.p95 << s.max;
          csv.EndRow();
        };
        for (const PoseParameter p : kAllPoseParameters) {
          row(PoseParameterName(p), PoseParameterUnit(p), m.values[Index(p)]);
        }
        row("ground", "m", m.ground_rms);
        row("ground@far", "m", m.ground_far);
      }
    }
    csv.Close();
  }
  {
    CsvFile csv(out + "/paper_experiment_ground.csv",
                {"kind", "sigma_px", "method", "x_m", "trials", "rms_m", "eq17_m"});
    for (const KindResults& k : all) {
      for (const MethodErrors& m : k.methods) {
        for (std::size_t i = 0; i < m.x.size(); ++i) {
          if (m.count[i] == 0) continue;
          csv << SituationName(k.kind) << k.sigma << m.method << m.x[i] << m.count[i]
              << std::sqrt(m.sum_sq[i] / m.count[i]) << std::sqrt(m.sum_sq_eq17[i] / m.count[i]);
          csv.EndRow();
        }
      }
    }
    csv.Close();
  }  // The farthest ground point's distance, for the column's name.
  double far_ahead = 0.0;
  for (const KindResults& k : all) {
    for (const MethodErrors& m : k.methods) far_ahead = std::max(far_ahead, m.far_ahead);
  }
  const std::string far_name = "ground@" + Significant(far_ahead, 3) + "m";
  std::ostringstream md;
  md << "## Paper experiment: image kinds (a)-(e)\n\n"
     << "`paper_experiment --trials " << FLAGS_trials << " --sigmas " << FLAGS_sigmas << " --kinds "
     << FLAGS_kinds << " --seed " << FLAGS_seed
     << (FLAGS_scenario.empty() ? "" : " --scenario " + FLAGS_scenario) << "` ("
     << Fixed(seconds, 0) << " s). "
     << (FLAGS_scenario.empty()
             ? "The paper's camera and pose (paper_track: 640x480, f = 480 px; yaw 1, pitch -10, "
               "roll 0.5 deg, height 0.6 m, lateral 0.3 m; lines at Y = -1.22, 0, 1.22 m, 20 "
               "points per line from 2 to 20 m), "
             : "The scenario's camera standing still on flat ground with its mount pose, ")
     << FLAGS_trials
     << " trials of independent Gaussian pixel noise per kind and noise level. opencv_static: "
        "an independent 20-view checkerboard session per trial with the same corner noise (the "
        "same sessions for every kind). RMS errors against the truth: angles in degrees, "
        "lengths in millimetres; ground: RMS back-projection error of 20 ground points from 2 "
        "to 20 m ahead, "
     << far_name
     << ": at the farthest, both over the trials whose estimate brings every one of them back "
        "to the ground (the others are listed under the table). In kinds (c) and (d) the "
        "lateral position is given, not estimated.\n\n";
  const char* kind_text[] = {"",
                             "(a) three lines and the vanishing point",
                             "(b) three lines, no vanishing point",
                             "(c) two lines and the vanishing point, lateral known",
                             "(d) two lines, no vanishing point, lateral known",
                             "(e) no lines: six ground points (double rectangle)"};
  for (std::size_t i = 0; i < all.size();) {
    const Situation kind = all[i].kind;
    md << "### " << kind_text[static_cast<int>(kind)] << "\n\n";
    MarkdownTable table({"σ (px)", "method", "solved", "yaw", "pitch", "roll", "height (mm)",
                         "lateral (mm)", "ground (mm)", far_name + " (mm)"});
    std::vector<std::string> misses;
    for (; i < all.size() && all[i].kind == kind; ++i) {
      for (const MethodErrors& m : all[i].methods) {
        std::vector<std::string> row = {
            Significant(all[i].sigma, 3), m.method,
            std::to_string(m.trials - m.failed) + "/" + std::to_string(m.trials)};
        for (const PoseParameter p : kAllPoseParameters) {
          const double rms = Rms(m.values[Index(p)]);
          row.push_back(IsAngle(p) ? Fixed(rms, 4) : Fixed(1000.0 * rms, 2));  // deg, mm
        }
        row.push_back(Fixed(1000.0 * Rms(m.ground_rms), 1));
        row.push_back(Fixed(1000.0 * Rms(m.ground_far), 1));
        table.AddRow(row);
        if (m.ground_misses > 0) {
          misses.push_back(m.method + " at σ = " + Significant(all[i].sigma, 3) +
                           " px: " + std::to_string(m.ground_misses) + " of " +
                           std::to_string(m.trials - m.failed));
        }
      }
    }
    md << table.str() << '\n';
    if (!misses.empty()) {
      md << "Trials whose estimate puts some ground point beyond its horizon (left out of the "
            "ground columns): ";
      for (std::size_t k = 0; k < misses.size(); ++k) md << (k ? "; " : "") << misses[k];
      md << ".\n\n";
    }
  }

  // The issue's target: (b) at 0.5 px, refined no worse than closed form for any parameter and
  // at least 1.5x lower for roll.
  for (const KindResults& k : all) {
    if (k.kind != Situation::kB || k.sigma != 0.5) continue;
    const MethodErrors* cf = nullptr;
    const MethodErrors* rf = nullptr;
    for (const MethodErrors& m : k.methods) {
      if (m.method == "closed_form") cf = &m;
      if (m.method == "refined") rf = &m;
    }
    if (!cf || !rf) continue;
    md << "**Target, kind (b) at σ = 0.5 px:** refined RMS no worse than the closed form's for "
          "any parameter, and at least 1.5× lower for roll.\n\n";
    MarkdownTable table(
        {"parameter", "closed form RMS", "refined RMS", "closed form / refined", "target", "met"});
    for (const PoseParameter p : kAllPoseParameters) {
      const double a = Rms(cf->values[Index(p)]), b = Rms(rf->values[Index(p)]);
      const double ratio = a / b;
      const double need = p == PoseParameter::kRoll ? 1.5 : 1.0;
      const bool met = ratio >= need;
      table.AddRow({PoseParameterName(p), Significant(a, 4), Significant(b, 4), Fixed(ratio, 4),
                    "≥ " + Fixed(need, 1), met ? "yes" : "**no**"});
    }
    md << table.str() << '\n';
  }
  md << "Figure: `paper_experiment_fig6.png`, the analogue of the paper's Fig. 6 for kind (b): "
        "error of the 20 ground points against their X, RMS over the trials (solid) and the "
        "paper's eq. 17 (dashed).\n";
  WriteText(out + "/paper_experiment.md", md.str());
}

int Run() {
  MakeOutputFolder(FLAGS_out);
  if (FLAGS_trials < 1) throw InputError("--trials: must be >= 1");
  const std::vector<double> sigmas = ParseNumberList(FLAGS_sigmas, "--sigmas");
  for (double s : sigmas) {
    if (!(s >= 0.0)) throw InputError("--sigmas: must be >= 0");
  }
  std::vector<Situation> kinds;
  for (const std::string& k : ParseNameList(FLAGS_kinds)) {
    Situation s = Situation::kAuto;
    try {
      s = ParseSituation(k);
    } catch (const InputError& e) {
      throw InputError(std::string("--kinds: ") + e.what());
    }
    if (s == Situation::kAuto) throw InputError("--kinds: name the kinds a..e, not auto");
    kinds.push_back(s);
  }
  if (kinds.empty()) throw InputError("--kinds: name at least one kind");
  const Scenario scenario = LoadScenario();
  const auto start = std::chrono::steady_clock::now();

  std::vector<MethodErrors> statics;
  for (std::size_t j = 0; j < sigmas.size(); ++j) {
    statics.push_back(StaticCalibrations(scenario, sigmas[j]));
  }
  std::vector<KindResults> all;
  for (Situation kind : kinds) {
    for (std::size_t j = 0; j < sigmas.size(); ++j) {
      all.push_back(RunKind(scenario, kind, static_cast<int>(kind), sigmas[j], statics[j]));
      LOG(INFO) << "kind " << SituationName(kind) << ", sigma " << sigmas[j] << " px: done";
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Write(all, seconds);
  std::cout << "paper_experiment: wrote " << FLAGS_out << "/paper_experiment.{csv,md} and "
            << "paper_experiment_ground.csv in " << Fixed(seconds, 1) << " s\n";
  return 0;
}

}  // namespace
}  // namespace groundcal::bench

int main(int argc, char** argv) {
  return groundcal::bench::BenchMain(
      argc, argv, "paper_experiment",
      "paper_experiment --out DIR [--trials N] [--sigmas 0.25,0.5,1,2] [--kinds a,b,c,d,e] "
      "[--seed S] [--scenario FILE]",
      &groundcal::bench::Run);
}
