#include "bench_support.h"

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <system_error>

#include "groundcal/error.h"

namespace groundcal::bench {

std::string SourcePath(const std::string& relative) {
  return std::string(GROUNDCAL_SOURCE_DIR) + "/" + relative;
}

int BenchMain(int argc, char** argv, const char* name, const char* usage, int (*run)()) {
  gflags::SetUsageMessage(usage);
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  try {
    return run();
  } catch (const InputError& e) {
    std::cerr << name << ": " << e.what() << '\n';
    return 2;
  } catch (const Error& e) {
    std::cerr << name << ": " << e.what() << '\n';
    return 1;
  }
}

void MakeOutputFolder(const std::string& folder, const std::string& flag) {
  if (folder.empty()) throw InputError(flag + ": name the output folder");
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error) throw InputError(flag + ": cannot create " + folder + ": " + error.message());
}

std::vector<double> ParseNumberList(const std::string& text, const std::string& flag) {
  std::vector<double> out;
  for (const std::string& item : ParseNameList(text)) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !std::isfinite(v)) {
      throw InputError(flag + ": '" + item + "' is not a number");
    }
    out.push_back(v);
  }
  if (out.empty()) throw InputError(flag + ": give at least one number");
  return out;
}

std::vector<std::string> ParseNameList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream list(text);
  for (std::string item; std::getline(list, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out) throw Error("cannot write " + path);
}

std::uint64_t SeedIndex(double value) {
  return static_cast<std::uint64_t>(std::llround(value * 1e6));
}

Simulation SimulateTrials(const Scenario& scenario, const TrialOptions& options) {
  Scenario s = scenario;
  s.seed = options.seed;
  s.road = RoadOptions();  // flat
  s.lines_on_profile = false;
  s.drive.frames = options.trials;
  s.drive.lateral_wander = Wander();
  s.drive.heading_wander = Wander();
  s.drive.ground_frame = GroundFrame::kVehicle;
  s.observation.situation = options.kind;
  s.observation.sigma_px = options.sigma_px;
  s.observation.outlier_fraction = options.outlier_fraction;
  s.observation.markers.clear();
  s.observation.pixel_decimals.reset();
  s.checkerboard.reset();
  return SimulateWithMotion(s);
}

std::vector<FrameEvaluation> EvaluateTrials(const Dataset& dataset, const Result& result) {
  const Evaluation evaluation = Evaluate(dataset, result, GroundPointOptions(), result.method);
  if (evaluation.without_truth > 0) {
    throw Error(result.method + ": " + std::to_string(evaluation.without_truth) +
                " frames have no truth in the dataset");
  }
  if (!evaluation.not_in_dataset.empty()) {
    throw Error(result.method + ": " + std::to_string(evaluation.not_in_dataset.size()) +
                " frames are not in the dataset");
  }
  std::vector<FrameEvaluation> out;
  for (const FrameEvaluation& f : evaluation.frames) {
    if (f.method == result.method) out.push_back(f);
  }
  return out;
}

}  // namespace groundcal::bench
