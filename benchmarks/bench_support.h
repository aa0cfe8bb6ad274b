// What the accuracy benchmarks (paper_experiment, undulating_road, efficiency) share: the output
// folder and its CSV and Markdown files, seeds derived from one base seed, and Monte Carlo trial
// datasets from a scenario.
#pragma once

#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <string>
#include <vector>

#include "groundcal/closed_form.h"
#include "groundcal/metrics.h"
#include "groundcal/simulator.h"

namespace groundcal::bench {

// The path of a file in the source tree (scenarios).
std::string SourcePath(const std::string& relative);

// The main() of an accuracy benchmark: parses the flags (gflags, with `usage`), starts glog on
// stderr, and runs `run`; an InputError (a bad flag or file) exits 2, any other Error 1, each
// with the message prefixed by `name`.
int BenchMain(int argc, char** argv, const char* name, const char* usage, int (*run)());

// Creates the folder (and its parents); throws InputError naming `flag` when it cannot.
void MakeOutputFolder(const std::string& folder, const std::string& flag = "--out");

// A CSV file written row by row; numbers with 10 significant digits, the same for the same
// values on every run (no time stamps). Throws Error when the file cannot be written.
class CsvFile {
 public:
  CsvFile(const std::string& path, std::initializer_list<const char*> columns);
  // One field; rows end with EndRow().
  CsvFile& operator<<(const std::string& field);
  CsvFile& operator<<(const char* field) { return *this << std::string(field); }
  CsvFile& operator<<(double value);
  CsvFile& operator<<(int value);
  void EndRow();
  void Close();  // flushes and checks; also done by the destructor (which cannot throw)
  ~CsvFile();

 private:
  std::string path_;
  std::ofstream out_;
  std::size_t columns_ = 0;
  std::size_t fields_ = 0;  // in the current row
};

// A Markdown table: a header row and rows of already formatted cells.
class MarkdownTable {
 public:
  explicit MarkdownTable(std::vector<std::string> header);
  void AddRow(std::vector<std::string> cells);
  std::string str() const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

// `value` with `digits` decimals.
std::string Fixed(double value, int digits);
// `value` with `digits` significant digits (general format).
std::string Significant(double value, int digits);

// A comma-separated list of numbers (`0.25,0.5,1`); throws InputError naming `flag`.
std::vector<double> ParseNumberList(const std::string& text, const std::string& flag);
// A comma-separated list of names (`a,b,c`), empty items dropped.
std::vector<std::string> ParseNameList(const std::string& text);

// Writes text to a file; throws Error when it cannot.
void WriteText(const std::string& path, const std::string& text);

// A seed for one part of an experiment, mixed from the base seed and up to three indices
// (splitmix64), so that every part is reproducible on its own. By convention `a` names the
// executable and the part (a kSeedTag below), so that no two parts share a seed.
std::uint64_t DeriveSeed(std::uint64_t base, std::uint64_t a, std::uint64_t b = 0,
                         std::uint64_t c = 0);
// An index for a parameter value (a noise level, a fraction): the value in millionths, so that
// a part's seed depends on its value, not on where it stands in a list of values.
std::uint64_t SeedIndex(double value);
enum SeedTag : std::uint64_t {
  kSeedPaperKinds = 101,   // paper_experiment: the image kinds
  kSeedPaperStatic = 102,  // paper_experiment: the checkerboard sessions
  kSeedEfficiencyNoise = 201,
  kSeedEfficiencyOutliers = 202,
};

// The five pose numbers' names and units, in PoseError order.
extern const char* const kPoseParameters[5];   // yaw, pitch, roll, height, lateral
const char* PoseParameterUnit(int parameter);  // deg, deg, deg, m, m
double PoseErrorComponent(const PoseError& error, int parameter);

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

// The error of every frame's pose of `result` against its truth (frames that failed are left
// out and counted in `failed`), per pose parameter.
struct FrameErrors {
  std::vector<PoseError> errors;
  std::vector<GroundPose> truths, estimates;
  int failed = 0;
};
FrameErrors CollectErrors(const Dataset& dataset, const Result& result);

}  // namespace groundcal::bench
