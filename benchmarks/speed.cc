// The speed targets of the closed form and the refinement in one run (closed_form_benchmark.cc
// and refine_benchmark.cc, compiled in), with the ratios to OpenCV measured in that same run:
// timings on shared machines are noisy, ratios measured side by side much less so.
//
//   speed --out DIR [--quick] [Google Benchmark flags, e.g. --benchmark_repetitions=3]
//
// --quick leaves out the 10 000-frame runs and the variants that no ratio uses. With
// repetitions, each benchmark's time is the median of its repetitions. Output in DIR:
// speed.csv (every benchmark) and speed.md (the ratios and their targets).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/tables.h"

namespace groundcal {
void RegisterRefineBenchmarks();  // refine_benchmark.cc
}  // namespace groundcal

namespace {

using groundcal::CsvWriter;
using groundcal::Fixed;
using groundcal::MarkdownTable;

// Keeps every iteration run's real and CPU time (ms) next to the console output.
class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  struct Times {
    std::vector<double> real_ms, cpu_ms;                // per repetition
    std::vector<double> median_real_ms, median_cpu_ms;  // Google Benchmark's median aggregate
    long long iterations = 0;
    std::string error;
  };
  std::map<std::string, Times> runs;
  std::vector<std::string> order;

  void ReportRuns(const std::vector<Run>& reports) override {
    for (const Run& r : reports) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (r.run_type != Run::RT_Iteration && !median) continue;
      // Aggregates are named "<run>_median"; file them under the run's name.
      const std::string name = r.run_name.str();
      if (!runs.count(name)) order.push_back(name);
      Times& t = runs[name];
      if (r.error_occurred) {
        t.error = r.error_message;
        continue;
      }
      const double to_ms = 1e3 / benchmark::GetTimeUnitMultiplier(r.time_unit);
      (median ? t.median_real_ms : t.real_ms).push_back(r.GetAdjustedRealTime() * to_ms);
      (median ? t.median_cpu_ms : t.cpu_ms).push_back(r.GetAdjustedCPUTime() * to_ms);
      if (!median) t.iterations = r.iterations;
    }
    ConsoleReporter::ReportRuns(reports);
  }
};

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The median over the repetitions (or Google Benchmark's median aggregate, when only the
// aggregates were reported).
double RealMs(const CollectingReporter::Times& t) {
  return t.real_ms.empty() ? Median(t.median_real_ms) : Median(t.real_ms);
}
double CpuMs(const CollectingReporter::Times& t) {
  return t.cpu_ms.empty() ? Median(t.median_cpu_ms) : Median(t.cpu_ms);
}

// The real time (ms) of the benchmark whose name starts with `prefix`; NaN if none ran, and then
// `why` says whether it failed.
double Time(const CollectingReporter& r, const std::string& prefix, std::string* why) {
  for (const std::string& name : r.order) {
    if (name.rfind(prefix, 0) != 0) continue;
    const auto& t = r.runs.at(name);
    if (!t.error.empty()) *why = "failed: " + t.error;
    return RealMs(t);
  }
  *why = "not run";
  return std::nan("");
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  bool quick = false;
  std::vector<char*> args = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--out=", 6) == 0) {
      out = argv[i] + 6;
    } else if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out = argv[++i];
    } else if (std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
    } else {
      args.push_back(argv[i]);
    }
  }
  if (out.empty()) {
    std::cerr << "speed: --out DIR is required\n"
                 "usage: speed --out DIR [--quick] [--benchmark_repetitions=N ...]\n";
    return 2;
  }
  std::error_code error;
  std::filesystem::create_directories(out, error);
  if (error) {
    std::cerr << "speed: --out: cannot create " << out << ": " << error.message() << '\n';
    return 2;
  }
  std::string filter =
      "--benchmark_filter=^(BM_|Refine/(mount|per_frame)/covariance:1/frames:(100|1000)/"
      "threads:1|SolvePnPLoop/frames:(100|1000)/|ClosedFormSeeding/frames:1000/)";
  const bool own_filter = std::any_of(args.begin(), args.end(), [](const char* a) {
    return std::strncmp(a, "--benchmark_filter", 18) == 0;
  });
  if (quick && !own_filter) args.push_back(filter.data());
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 2;
  groundcal::RegisterRefineBenchmarks();
  CollectingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  std::ofstream csv(out + "/speed.csv");
  CsvWriter table(
      csv, {"benchmark", "repetitions", "iterations", "real_time_ms", "cpu_time_ms", "error"},
      /*significant_digits=*/6);
  for (const std::string& name : reporter.order) {
    const auto& t = reporter.runs.at(name);
    table << name << static_cast<long long>(std::max(t.real_ms.size(), t.median_real_ms.size()))
          << static_cast<long long>(t.iterations) << RealMs(t) << CpuMs(t) << t.error;
    table.EndRow();
  }
  struct Ratio {
    std::string what, numerator, denominator, target;
    double value;
    bool met;
    std::string why;  // when there is no value
  };
  std::vector<Ratio> ratios;
  const auto faster = [&](const std::string& what, const std::string& ours,
                          const std::string& theirs, double at_least) {
    std::string why_a, why_b;
    const double v = Time(reporter, theirs, &why_a) / Time(reporter, ours, &why_b);
    ratios.push_back({what, theirs, ours, "≥ " + Fixed(at_least, 0) + "×", v, v >= at_least,
                      why_a.empty() ? why_b : why_a});
  };
  faster("closed form vs IPPE, no distortion", "BM_ClosedForm_NoDistortion",
         "BM_SolvePnP_IPPE_NoDistortion", 5.0);
  faster("closed form vs IPPE, with distortion", "BM_ClosedForm_Distortion",
         "BM_SolvePnP_IPPE_Distortion", 5.0);
  faster("closed form vs ITERATIVE, no distortion", "BM_ClosedForm_NoDistortion",
         "BM_SolvePnP_Iterative_NoDistortion", 5.0);
  faster("closed form vs ITERATIVE, with distortion", "BM_ClosedForm_Distortion",
         "BM_SolvePnP_Iterative_Distortion", 5.0);
  const auto slower = [&](const std::string& what, const std::string& ours,
                          const std::string& theirs, double at_most) {
    std::string why_a, why_b;
    const double v = Time(reporter, ours, &why_a) / Time(reporter, theirs, &why_b);
    ratios.push_back({what, ours, theirs, "≤ " + Fixed(at_most, 0) + "×", v, v <= at_most,
                      why_a.empty() ? why_b : why_a});
  };
  slower("refine, mount model, 1000 frames (with covariance) vs a solvePnP loop",
         "Refine/mount/covariance:1/frames:1000/threads:1", "SolvePnPLoop/frames:1000/", 5.0);
  slower("refine, per_frame model, 1000 frames (with covariance) vs a solvePnP loop",
         "Refine/per_frame/covariance:1/frames:1000/threads:1", "SolvePnPLoop/frames:1000/", 5.0);

  std::ostringstream md;
  md << "## Speed\n\n"
     << "`speed" << (quick ? " --quick" : "")
     << "`: the Google Benchmark targets of closed_form_benchmark and refine_benchmark in one "
        "run; each ratio is of two median real times measured in that run (speed.csv has every "
        "benchmark).\n\n";
  MarkdownTable ratio_table({"ratio", "value", "target", "met"});
  for (const Ratio& r : ratios) {
    ratio_table.AddRow({r.what, std::isnan(r.value) ? r.why : Fixed(r.value, 2) + "×", r.target,
                        std::isnan(r.value) ? "-" : (r.met ? "yes" : "**no**")});
  }
  md << ratio_table.str();
  // Growth with the number of frames: t ~ frames^k.
  const std::string big = quick ? "1000" : "10000", small = quick ? "100" : "1000";
  for (const char* model : {"mount", "per_frame"}) {
    const std::string base = std::string("Refine/") + model + "/covariance:1/frames:";
    std::string why;
    const double a = Time(reporter, base + small + "/threads:1", &why);
    const double b = Time(reporter, base + big + "/threads:1", &why);
    if (std::isnan(a) || std::isnan(b)) continue;
    md << "\nRefine, " << model << " model with covariance: " << Fixed(a, 1) << " ms for " << small
       << " frames, " << Fixed(b, 1) << " ms for " << big << "; time ∝ frames^"
       << Fixed(std::log10(b / a), 2) << " (target: linear, exponent ≈ 1).";
  }
  md << '\n';
  std::ofstream md_file(out + "/speed.md");
  md_file << md.str();
  csv.close();
  md_file.close();
  if (!csv || !md_file) {
    std::cerr << "speed: cannot write " << out << "/speed.{csv,md}\n";
    return 1;
  }
  std::cout << "speed: wrote " << out << "/speed.{csv,md}\n";
  return 0;
}
