// groundcal compare: every method on one dataset (closed form, refined, the OpenCV baselines),
// a result file per method, and their error statistics against the truth as CSV, Markdown and
// a text table (library: groundcal/evaluation.h).
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli.h"
#include "groundcal/baselines.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/evaluation.h"
#include "groundcal/output_file.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"

DEFINE_string(methods, "closed_form,refined,opencv_static,opencv_pnp",
              "compare: the methods, comma-separated: closed_form, refined, opencv_static, "
              "opencv_pnp (= opencv_pnp_ippe, opencv_pnp_iterative, opencv_pnp_sqpnp)");

namespace groundcal::cli {
namespace {

// The methods `compare` knows, in the order of its default list.
const char* const kCompareMethods[] = {"closed_form",     "refined",         "opencv_static",
                                       "opencv_pnp",      "opencv_pnp_ippe", "opencv_pnp_iterative",
                                       "opencv_pnp_sqpnp"};

// --methods, opencv_pnp expanded into its three variants.
std::vector<std::string> MethodsFromFlag() {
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
  return methods;
}

// comparison.md: what the numbers are, the table, and the methods left out.
std::string ComparisonMarkdown(const std::vector<ParameterSummary>& summary,
                               const GroundPointOptions& gp,
                               const std::vector<std::string>& notes) {
  std::ostringstream md;
  md << "# Comparison on " << FLAGS_dataset << "\n\n"
     << "Errors against truth (estimate - truth): angles in degrees, lengths in metres; mean of "
        "the signed errors, RMS, median, 95th percentile and maximum of their absolute values. "
        "ground: back-projection error of "
     << gp.count << " ground points from " << gp.x_near << " to " << gp.x_far
     << " m ahead of the camera (RMS per frame; ground@far: the farthest visible point).\n\n"
     << SummaryMarkdownTable(summary).str();
  for (const std::string& n : notes) md << "\n- " << n;
  if (!notes.empty()) md << '\n';
  return md.str();
}

// The files compare writes into --out: a result per method, then the comparison.
std::vector<std::string> OutputNames(const std::vector<std::string>& methods) {
  std::vector<std::string> names;
  for (const std::string& m : methods) names.push_back(m + ".json");
  names.push_back("comparison.csv");
  names.push_back("comparison.md");
  return names;
}

// One method's result on the dataset. Throws DegenerateError when the method cannot run on it.
Result RunMethod(const std::string& method, const Dataset& dataset, const RefineOptions& refine) {
  if (method == "closed_form") return SolveDataset(dataset, ClosedFormOptions(), FLAGS_dataset);
  if (method == "refined") return Refine(dataset, refine, FLAGS_dataset);
  if (method == "opencv_static") {
    return SolveOpenCvStatic(dataset, OpenCvStaticOptions(), FLAGS_dataset);
  }
  OpenCvPnpOptions pnp;
  pnp.method = ParsePnpMethod(method.substr(std::string("opencv_pnp_").size()));
  return SolveOpenCvPnp(dataset, pnp, FLAGS_dataset);
}

// Every file goes into an OutputFolder: --out gets the whole set or, on an error or a kill,
// keeps what it held (output_file.h).
int RunCompare() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_out, "out");
  const std::vector<std::string> methods = MethodsFromFlag();
  std::vector<FlagPath> outputs = {{"--out", FLAGS_out}};
  for (const std::string& name : OutputNames(methods)) {
    outputs.push_back({"--out", FLAGS_out + "/" + name});
  }
  RefuseOutputOverInput({{"--dataset", FLAGS_dataset}}, outputs, /*stdout_is_output=*/true);
  const GroundPointOptions gp = GroundPointsFromFlags();
  const bool explicit_methods = !gflags::GetCommandLineFlagInfoOrDie("methods").is_default;
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const RefineOptions refine = RefineOptionsFromFlags();
  OutputFolder folder(FLAGS_out);

  std::vector<FrameEvaluation> rows;
  std::vector<std::string> notes;
  bool any_failed = false;
  int ran = 0, left_out = 0;
  for (const std::string& method : methods) {
    if (method == "opencv_static" && !dataset.checkerboard) {
      if (explicit_methods) {
        throw InputError(FLAGS_dataset +
                         ": checkerboard: the dataset has no checkerboard session, which "
                         "opencv_static needs");
      }
      notes.push_back("opencv_static: skipped, the dataset has no checkerboard session");
      continue;
    }
    if (method.rfind("opencv_pnp_", 0) == 0 && !explicit_methods &&
        std::none_of(dataset.frames.begin(), dataset.frames.end(),
                     [](const Frame& f) { return !f.ground_points.empty(); })) {
      notes.push_back(method + ": skipped, no frame has ground points");
      continue;
    }
    Result result;
    try {
      result = RunMethod(method, dataset, refine);
    } catch (const DegenerateError& e) {
      // The method cannot run on this dataset: the others can. The run partly failed.
      LOG(WARNING) << method << ": left out: " << e.what();
      notes.push_back(method + ": left out, it cannot run on this dataset: " + e.what());
      any_failed = true;
      ++left_out;
      continue;
    }
    ++ran;
    const std::string name = method + ".json";
    std::ostringstream text;
    WriteResult(result, text);
    folder.Write(name, text.str());
    WarnAboutFailedFrames(result);
    any_failed = any_failed || result.summary.failed > 0;
    LOG(INFO) << method << ": " << result.summary.ok << " of " << result.summary.frames
              << " frames in " << result.summary.seconds << " s -> " << folder.PathOf(name);
    // A refinement's closed-form seed is the closed_form method's business.
    Evaluation evaluation = Evaluate(dataset, result, gp, folder.PathOf(name));
    for (FrameEvaluation& r : evaluation.frames) {
      if (r.method == result.method) rows.push_back(std::move(r));
    }
  }
  const std::vector<ParameterSummary> summary = Summarize(rows);
  if (ran == 0 && left_out > 0) {
    std::cerr << "groundcal compare: no method could run on " << FLAGS_dataset
              << ", nothing written to " << FLAGS_out << '\n';
    return kExitFramesFailed;
  }
  if (summary.empty()) {
    throw InputError(FLAGS_dataset + ": no frame has a truth pose, so nothing can be compared");
  }
  std::ostringstream csv;
  WriteSummaryCsv(summary, csv);
  folder.Write("comparison.csv", csv.str());
  folder.Write("comparison.md", ComparisonMarkdown(summary, gp, notes));
  folder.Commit();
  WriteSummaryText(summary, std::cout);
  for (const std::string& n : notes) std::cout << n << '\n';
  return any_failed ? kExitFramesFailed : kExitOk;
}

}  // namespace

const Verb& CompareVerb() {
  static const Verb verb = [] {
    Verb v = {
        "compare",
        "groundcal compare --dataset D [--methods closed_form,refined,opencv_static,"
        "opencv_pnp] --out DIR",
        "groundcal compare --dataset datasets/examples/undulating_road.json --out road-comparison",
        {"dataset", "out", "methods"},
        &RunCompare};
    // Given, each method must run; by default those the dataset cannot run are left out.
    v.defaults = {{"methods", FLAGS_methods,
                   "those the dataset cannot run left out: opencv_static without a checkerboard "
                   "session, opencv_pnp without ground points"}};
    v.flags.insert(v.flags.end(), GroundPointFlags().begin(), GroundPointFlags().end());
    v.flags.insert(v.flags.end(), RefineFlags().begin(), RefineFlags().end());
    return v;
  }();
  return verb;
}

}  // namespace groundcal::cli
