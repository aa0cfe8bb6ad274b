// Monte Carlo against the Cramer-Rao bound (geometry.md, "Accuracy limit"): the RMSE of each
// pose number over many trials divided by the square root of its bound, for the closed form and
// the refinement, against the pixel noise and against the fraction of outliers. The set-up is
// the paper's kind (b) on the paper_track scenario (geometry.md's worked example: three lines,
// 20 points each from 2 to 20 m, 640x480, f = 480 px).
//
//   closed_form         SolveDataset
//   closed_form_reject  SolveDataset with outlier rejection in the line fits (threshold 4 sigma)
//   refined             Refine, per_frame, trivial loss (the covariance gives each frame's sigma)
//   refined_cauchy      Refine with a Cauchy loss of scale 2 sigma
//
// Without outliers the first and third are run; with outliers all four. The bound is for
// Gaussian noise alone: with outliers it says how close a robust method comes to what it would
// reach on the clean points.
//
// Output in --out: efficiency.csv and efficiency.md (columns: benchmarks/README.md).
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "bench_support.h"
#include "groundcal/closed_form.h"
#include "groundcal/error.h"
#include "groundcal/metrics.h"
#include "groundcal/refine.h"
#include "groundcal/simulator.h"

DEFINE_string(out, "", "output folder (created)");
DEFINE_string(scenario, "", "scenario (default: datasets/scenarios/paper_track.json)");
DEFINE_int32(trials, 300, "trials per noise level and outlier fraction (>= 2)");
DEFINE_string(sigmas, "0.1,0.25,0.5,1,2", "pixel noise levels without outliers, px");
DEFINE_string(outliers, "0.02,0.05,0.1,0.2", "outlier fractions (at --outlier_sigma)");
DEFINE_double(outlier_sigma, 0.5, "the pixel noise of the outlier runs, px");
DEFINE_uint64(seed, 1, "base seed; every run's seed derives from it");

namespace groundcal::bench {
namespace {

struct Row {
  double sigma = 0.0, outliers = 0.0;
  std::string method;
  int trials = 0, solved = 0;
  // Per pose parameter (Index).
  double rmse[kPoseParameterCount] = {}, bound[kPoseParameterCount] = {};
  double reported[kPoseParameterCount] = {};  // mean 1-sigma the method reported (refined), or < 0
};

// sqrt of the bound's diagonal at noise sigma (it scales with sigma).
Eigen::Matrix<double, 5, 1> SqrtBound(const Scenario& scenario, double sigma) {
  TrialOptions clean;
  clean.trials = 1;
  clean.sigma_px = 0.0;
  const Simulation sim = SimulateTrials(scenario, clean);
  const Frame& frame = sim.dataset.frames[0];
  const Eigen::Matrix<double, 5, 5> crlb = CramerRaoBound(
      sim.dataset.camera.K(), *frame.truth, FrameLineSetViews(sim.dataset, frame, false), 1.0);
  return sigma * crlb.diagonal().cwiseSqrt();
}

Row Measure(const std::string& method, const Dataset& d, const Result& result, double sigma,
            double outliers, const Eigen::Matrix<double, 5, 1>& bound) {
  Row row;
  row.sigma = sigma;
  row.outliers = outliers;
  row.method = method;
  row.trials = static_cast<int>(result.frames.size());
  const std::vector<FrameEvaluation> frames = EvaluateTrials(d, result);
  row.solved = static_cast<int>(
      std::count_if(frames.begin(), frames.end(), [](const FrameEvaluation& f) { return f.ok; }));
  int with_sigma = 0;
  for (const FrameResult& f : result.frames) {
    if (!f.ok || !f.sigma) continue;
    ++with_sigma;
    for (const PoseParameter p : kAllPoseParameters) row.reported[Index(p)] += Get(*f.sigma, p);
  }
  for (const PoseParameter p : kAllPoseParameters) {
    std::vector<double> v;
    for (const FrameEvaluation& f : frames) {
      if (f.ok) v.push_back(Get(f.error, p));
    }
    const int k = Index(p);
    row.rmse[k] = ComputeStats(v).rms;
    row.bound[k] = bound[k];
    row.reported[k] = with_sigma > 0 ? row.reported[k] / with_sigma : -1.0;
  }
  return row;
}

std::vector<Row> RunLevel(const Scenario& scenario, double sigma, double outliers,
                          std::uint64_t seed) {
  TrialOptions trial;
  trial.trials = FLAGS_trials;
  trial.sigma_px = sigma;
  trial.outlier_fraction = outliers;
  trial.seed = seed;
  const Simulation sim = SimulateTrials(scenario, trial);
  const Dataset& d = sim.dataset;
  const Eigen::Matrix<double, 5, 1> bound = SqrtBound(scenario, sigma);
  std::vector<Row> rows;
  rows.push_back(Measure("closed_form", d, SolveDataset(d), sigma, outliers, bound));
  if (outliers > 0.0) {
    ClosedFormOptions reject;
    reject.reject_outliers = true;
    reject.outlier_threshold = 4.0 * sigma;
    rows.push_back(
        Measure("closed_form_reject", d, SolveDataset(d, reject), sigma, outliers, bound));
  }
  RefineOptions refine;
  rows.push_back(Measure("refined", d, Refine(d, refine), sigma, outliers, bound));
  if (outliers > 0.0) {
    RefineOptions cauchy;
    cauchy.loss = LossType::kCauchy;
    cauchy.loss_scale = 2.0 * sigma;
    rows.push_back(Measure("refined_cauchy", d, Refine(d, cauchy), sigma, outliers, bound));
  }
  return rows;
}

void Write(const std::vector<Row>& rows, double seconds) {
  CsvFile csv(FLAGS_out + "/efficiency.csv",
              {"sigma_px", "outlier_fraction", "method", "parameter", "trials", "solved", "rmse",
               "sqrt_crlb", "ratio", "mean_reported_sigma"});
  for (const Row& r : rows) {
    for (int p = 0; p < kPoseParameterCount; ++p) {
      csv << r.sigma << r.outliers << r.method << PoseParameterName(kAllPoseParameters[p])
          << r.trials << r.solved << r.rmse[p] << r.bound[p] << r.rmse[p] / r.bound[p];
      if (r.reported[p] >= 0.0) {
        csv << r.reported[p];
      } else {
        csv << "";
      }
      csv.EndRow();
    }
  }
  csv.Close();

  std::ostringstream md;
  md << "## Efficiency against the Cramér–Rao bound\n\n"
     << "`efficiency --trials " << FLAGS_trials << " --sigmas " << FLAGS_sigmas << " --outliers "
     << FLAGS_outliers << " --outlier_sigma " << FLAGS_outlier_sigma << " --seed " << FLAGS_seed
     << (FLAGS_scenario.empty() ? "" : " --scenario " + FLAGS_scenario) << "` ("
     << Fixed(seconds, 0) << " s). Kind (b) on "
     << (FLAGS_scenario.empty() ? "the paper's camera (geometry.md's worked example)"
                                : "the scenario's camera")
     << ", " << FLAGS_trials
     << " trials per row. Each cell: RMSE / √CRLB (1 is the bound). `reported σ / RMSE`: the "
        "refinement's mean 1-σ over its RMSE (1: the error bars are right).\n\n";
  MarkdownTable table({"σ (px)", "outliers", "method", "solved", "yaw", "pitch", "roll", "height",
                       "lateral", "reported σ / RMSE (yaw … lateral)"});
  for (const Row& r : rows) {
    std::vector<std::string> cells = {Significant(r.sigma, 3),
                                      Significant(100.0 * r.outliers, 3) + " %", r.method,
                                      std::to_string(r.solved) + "/" + std::to_string(r.trials)};
    for (int p = 0; p < kPoseParameterCount; ++p) cells.push_back(Fixed(r.rmse[p] / r.bound[p], 3));
    std::string reported;
    for (int p = 0; p < kPoseParameterCount && r.reported[0] >= 0.0; ++p) {
      reported += (p ? " " : "") + Fixed(r.reported[p] / r.rmse[p], 2);
    }
    cells.push_back(reported.empty() ? "-" : reported);
    table.AddRow(cells);
  }
  md << table.str() << '\n';
  // The target: refined within 1.15x the bound at every sigma without outliers.
  double worst = 0.0;
  std::string where;
  for (const Row& r : rows) {
    if (r.outliers != 0.0 || r.method != "refined") continue;
    for (int p = 0; p < kPoseParameterCount; ++p) {
      if (r.rmse[p] / r.bound[p] > worst) {
        worst = r.rmse[p] / r.bound[p];
        where = std::string(PoseParameterName(kAllPoseParameters[p])) +
                " at σ = " + Significant(r.sigma, 3) + " px";
      }
    }
  }
  const double standard_error = 1.0 / std::sqrt(2.0 * FLAGS_trials);
  md << "**Target:** refined within 1.15× the bound at every σ without outliers: worst "
     << Fixed(worst, 3) << " (" << where << ") — " << (worst <= 1.15 ? "met" : "**not met**")
     << ". With " << FLAGS_trials << " trials an RMSE has a relative standard error of about "
     << Fixed(100.0 * standard_error, 1) << " %.\n\n"
     << "Figure: `efficiency.png`, RMSE / √CRLB against σ (left) and against the outlier "
        "fraction at σ = "
     << Significant(FLAGS_outlier_sigma, 3) << " px (right).\n";
  WriteText(FLAGS_out + "/efficiency.md", md.str());
}

int Run() {
  MakeOutputFolder(FLAGS_out);
  if (FLAGS_trials < 2) throw InputError("--trials: must be >= 2");
  const std::vector<double> sigmas = ParseNumberList(FLAGS_sigmas, "--sigmas");
  for (double s : sigmas) {
    if (!(s > 0.0)) throw InputError("--sigmas: must be > 0 (the bound is 0 without noise)");
  }
  std::vector<double> outliers;
  if (!FLAGS_outliers.empty()) outliers = ParseNumberList(FLAGS_outliers, "--outliers");
  for (double f : outliers) {
    if (!(f > 0.0 && f < 1.0)) throw InputError("--outliers: fractions must be in (0, 1)");
  }
  if (!(FLAGS_outlier_sigma > 0.0)) throw InputError("--outlier_sigma: must be > 0");
  const Scenario scenario = ReadScenarioFile(
      FLAGS_scenario.empty() ? SourcePath("datasets/scenarios/paper_track.json") : FLAGS_scenario);
  const auto start = std::chrono::steady_clock::now();
  std::vector<Row> rows;
  for (std::size_t i = 0; i < sigmas.size(); ++i) {
    for (Row& r : RunLevel(scenario, sigmas[i], 0.0,
                           DeriveSeed(FLAGS_seed, kSeedEfficiencyNoise, SeedIndex(sigmas[i])))) {
      rows.push_back(r);
    }
    LOG(INFO) << "sigma " << sigmas[i] << " px: done";
  }
  for (std::size_t i = 0; i < outliers.size(); ++i) {
    for (Row& r : RunLevel(scenario, FLAGS_outlier_sigma, outliers[i],
                           DeriveSeed(FLAGS_seed, kSeedEfficiencyOutliers,
                                      SeedIndex(FLAGS_outlier_sigma), SeedIndex(outliers[i])))) {
      rows.push_back(r);
    }
    LOG(INFO) << "outliers " << outliers[i] << ": done";
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Write(rows, seconds);
  std::cout << "efficiency: wrote " << FLAGS_out << "/efficiency.{csv,md}\n";
  return 0;
}

}  // namespace
}  // namespace groundcal::bench

int main(int argc, char** argv) {
  return groundcal::bench::BenchMain(
      argc, argv, "efficiency",
      "efficiency --out DIR [--trials N] [--sigmas 0.1,0.25,0.5,1,2] [--outliers "
      "0.02,0.05,0.1,0.2] [--outlier_sigma S] [--seed S] [--scenario FILE]",
      &groundcal::bench::Run);
}
