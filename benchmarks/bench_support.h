// What the accuracy benchmarks (paper_experiment, undulating_road, efficiency) share beyond the
// library's tables (groundcal/tables.h), evaluation (groundcal/evaluation.h) and seeds
// (groundcal/random.h): their main(), the output folder, list flags, and Monte Carlo trial
// datasets from a scenario.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "groundcal/closed_form.h"
#include "groundcal/evaluation.h"
#include "groundcal/metrics.h"
#include "groundcal/random.h"
#include "groundcal/simulator.h"
#include "groundcal/tables.h"

namespace groundcal::bench {

// The path of a file in the source tree (scenarios).
std::string SourcePath(const std::string& relative);

// The main() of an accuracy benchmark: parses the flags (gflags, with `usage`), starts glog on
// stderr, and runs `run`; an InputError (a bad flag or file) exits 2, any other Error 1, each
// with the message prefixed by `name`.
int BenchMain(int argc, char** argv, const char* name, const char* usage, int (*run)());

// Creates the folder (and its parents); throws InputError naming `flag` when it cannot.
void MakeOutputFolder(const std::string& folder, const std::string& flag = "--out");

// A comma-separated list of numbers (`0.25,0.5,1`); throws InputError naming `flag`.
std::vector<double> ParseNumberList(const std::string& text, const std::string& flag);
// A comma-separated list of names (`a,b,c`), empty items dropped.
std::vector<std::string> ParseNameList(const std::string& text);

// Writes text to a file; throws Error when it cannot.
void WriteText(const std::string& path, const std::string& text);

// Seeds: DeriveSeed (groundcal/random.h) of the base seed and up to three indices, so that every
// part is reproducible on its own. By convention the first index names the executable and the
// part (a kSeedTag below), so that no two parts share a seed. An index for a parameter value (a
// noise level, a fraction): the value in millionths, so that a part's seed depends on its value,
// not on where it stands in a list of values.
std::uint64_t SeedIndex(double value);
enum SeedTag : std::uint64_t {
  kSeedPaperKinds = 101,   // paper_experiment: the image kinds
  kSeedPaperStatic = 102,  // paper_experiment: the checkerboard sessions
  kSeedEfficiencyNoise = 201,
  kSeedEfficiencyOutliers = 202,
};

// Monte Carlo trials of one image kind: the scenario's camera standing still on flat ground
// (every frame the same true pose, the scenario's mount), `trials` frames of independent
// noise. Markers and the checkerboard session are left out; wander and road are switched off.
struct TrialOptions {
  Situation kind = Situation::kB;
  int trials = 100;
  double sigma_px = 0.5;
  double outlier_fraction = 0.0;
  std::uint64_t seed = 1;
};
Simulation SimulateTrials(const Scenario& scenario, const TrialOptions& options);

// The frames of `result` against their truth (groundcal/evaluation.h): the result's own
// estimates, not a refinement's closed-form seeds; frames that failed are there, not ok. Throws
// Error when a frame has no truth (every trial has one).
std::vector<FrameEvaluation> EvaluateTrials(const Dataset& dataset, const Result& result);

}  // namespace groundcal::bench
