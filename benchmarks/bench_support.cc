#include "bench_support.h"

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <system_error>
#include <utility>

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

CsvFile::CsvFile(const std::string& path, std::initializer_list<const char*> columns)
    : path_(path), out_(path), columns_(columns.size()) {
  if (!out_) throw Error("cannot write " + path);
  out_ << std::setprecision(10);
  for (const char* c : columns) *this << c;
  EndRow();
}

CsvFile& CsvFile::operator<<(const std::string& field) {
  if (fields_ > 0) out_ << ',';
  out_ << field;
  ++fields_;
  return *this;
}

CsvFile& CsvFile::operator<<(double value) {
  std::ostringstream s;
  s << std::setprecision(10) << value;
  return *this << s.str();
}

CsvFile& CsvFile::operator<<(int value) { return *this << std::to_string(value); }

void CsvFile::EndRow() {
  if (fields_ != columns_) {
    throw Error(path_ + ": a row of " + std::to_string(fields_) + " fields, the header has " +
                std::to_string(columns_));
  }
  out_ << '\n';
  fields_ = 0;
}

void CsvFile::Close() {
  if (!out_.is_open()) return;
  out_.close();
  if (!out_) throw Error("cannot write " + path_);
}

CsvFile::~CsvFile() {
  if (out_.is_open()) out_.close();
}

MarkdownTable::MarkdownTable(std::vector<std::string> header) : header_(std::move(header)) {}

void MarkdownTable::AddRow(std::vector<std::string> cells) { rows_.push_back(std::move(cells)); }

std::string MarkdownTable::str() const {
  std::ostringstream s;
  const auto row = [&](const std::vector<std::string>& cells) {
    s << '|';
    for (const std::string& c : cells) s << ' ' << c << " |";
    s << '\n';
  };
  row(header_);
  s << '|';
  for (std::size_t i = 0; i < header_.size(); ++i) s << "---|";
  s << '\n';
  for (const auto& r : rows_) row(r);
  return s.str();
}

std::string Fixed(double value, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << value;
  return s.str();
}

std::string Significant(double value, int digits) {
  std::ostringstream s;
  s << std::setprecision(digits) << value;
  return s.str();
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

namespace {
std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
}  // namespace

std::uint64_t DeriveSeed(std::uint64_t base, std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  // Every input through a full mixing step of its own, so that no two tuples that differ
  // share a seed by arithmetic accident ((S, a) against (S + 1, a - 1), say).
  std::uint64_t x = SplitMix64(base);
  for (const std::uint64_t v : {a, b, c}) x = SplitMix64(x ^ SplitMix64(v));
  return x;
}

std::uint64_t SeedIndex(double value) {
  return static_cast<std::uint64_t>(std::llround(value * 1e6));
}

const char* const kPoseParameters[5] = {"yaw", "pitch", "roll", "height", "lateral"};

const char* PoseParameterUnit(int parameter) { return parameter < 3 ? "deg" : "m"; }

double PoseErrorComponent(const PoseError& error, int parameter) {
  switch (parameter) {
    case 0:
      return error.yaw;
    case 1:
      return error.pitch;
    case 2:
      return error.roll;
    case 3:
      return error.height;
    default:
      return error.lateral;
  }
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

FrameErrors CollectErrors(const Dataset& dataset, const Result& result) {
  std::map<std::string, const Frame*> by_id;
  for (const Frame& f : dataset.frames) by_id[f.id] = &f;
  FrameErrors out;
  for (const FrameResult& fr : result.frames) {
    const auto it = by_id.find(fr.id);
    if (it == by_id.end() || !it->second->truth) {
      throw Error(result.method + ": frame " + fr.id + " has no truth in the dataset");
    }
    if (!fr.ok) {
      ++out.failed;
      continue;
    }
    out.errors.push_back(PoseDifference(fr.pose, *it->second->truth));
    out.truths.push_back(*it->second->truth);
    out.estimates.push_back(fr.pose);
  }
  return out;
}

}  // namespace groundcal::bench
