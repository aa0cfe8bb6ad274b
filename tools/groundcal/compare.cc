// groundcal compare: every method on one dataset (closed form, refined, the OpenCV baselines),
// a result file per method, and their error statistics against the truth as CSV, Markdown and
// a text table (library: groundcal/evaluation.h).
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "cli.h"
#include "groundcal/baselines.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/evaluation.h"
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

int RunCompare() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_out, "out");
  const GroundPointOptions gp = GroundPointsFromFlags();
  const std::vector<std::string> methods = MethodsFromFlag();
  const bool explicit_methods = !gflags::GetCommandLineFlagInfoOrDie("methods").is_default;
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const RefineOptions refine = RefineOptionsFromFlags();
  std::error_code error;
  std::filesystem::create_directories(FLAGS_out, error);
  if (error) throw InputError("--out: cannot create " + FLAGS_out + ": " + error.message());

  std::vector<FrameEvaluation> rows;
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
    // A refinement's closed-form seed is the closed_form method's business.
    Evaluation evaluation = Evaluate(dataset, result, gp, path);
    for (FrameEvaluation& r : evaluation.frames) {
      if (r.method == result.method) rows.push_back(std::move(r));
    }
  }
  const std::vector<ParameterSummary> summary = Summarize(rows);
  if (summary.empty()) {
    throw InputError(FLAGS_dataset + ": no frame has a truth pose, so nothing can be compared");
  }
  std::ofstream csv(FLAGS_out + "/comparison.csv");
  WriteSummaryCsv(summary, csv);
  std::ofstream md(FLAGS_out + "/comparison.md");
  md << ComparisonMarkdown(summary, gp, notes);
  if (!csv || !md) throw Error("cannot write the comparison into " + FLAGS_out);
  WriteSummaryText(summary, std::cout);
  for (const std::string& n : notes) std::cout << n << '\n';
  return any_failed ? kExitFramesFailed : kExitOk;
}

}  // namespace

const Verb& CompareVerb() {
  static const Verb verb = [] {
    Verb v = {"compare",
              "groundcal compare --dataset D [--methods closed_form,refined,opencv_static,"
              "opencv_pnp] --out DIR",
              "groundcal compare --dataset road.json --out road-comparison",
              {"dataset", "out", "methods"},
              &RunCompare};
    v.flags.insert(v.flags.end(), GroundPointFlags().begin(), GroundPointFlags().end());
    v.flags.insert(v.flags.end(), RefineFlags().begin(), RefineFlags().end());
    return v;
  }();
  return verb;
}

}  // namespace groundcal::cli
