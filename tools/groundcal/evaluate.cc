// groundcal evaluate: a result against its dataset's truth, per frame (errors, or the estimates
// next to the truth) and summarised (library: groundcal/evaluation.h).
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <iostream>
#include <string>
#include <vector>

#include "cli.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/evaluation.h"
#include "groundcal/metrics.h"
#include "groundcal/result.h"
#include "groundcal/tables.h"

DEFINE_string(result, "",
              "a result file (solve's, refine's): evaluate compares it with the dataset's truth, "
              "overlay, bev and report draw it, export converts it");
DEFINE_bool(csv, false, "evaluate: print CSV instead of a table");
DEFINE_bool(poses, false,
            "evaluate: print each frame's estimate next to its truth, then the error summary");
DEFINE_double(ground_near, groundcal::GroundPointOptions{}.x_near,
              "evaluate: nearest ground point ahead of the camera, m");
DEFINE_double(ground_far, groundcal::GroundPointOptions{}.x_far,
              "evaluate: farthest ground point ahead of the camera, m");

namespace groundcal::cli {
namespace {

// "\"a\", \"b\", ... (12 frames)": a few ids, for a message (each cut to 60 bytes, control
// characters as '?', so that a hostile id keeps the message on one short line).
std::string SomeIds(const std::vector<std::string>& ids) {
  constexpr std::size_t kShown = 5, kBytes = 60;
  std::string text;
  for (std::size_t k = 0; k < ids.size() && k < kShown; ++k) {
    std::string id = ids[k].substr(0, kBytes);
    for (char& c : id) c = static_cast<unsigned char>(c) < 0x20 || c == 0x7f ? '?' : c;
    text += (k ? ", \"" : "\"") + id + (ids[k].size() > kBytes ? "...\"" : "\"");
  }
  if (ids.size() > kShown) text += ", ... (" + std::to_string(ids.size()) + " frames)";
  return text;
}

// A ground error that is NaN (the estimate does not bring every point back to the ground) as
// an empty CSV field or a dash.
std::string OrEmpty(double v) { return std::isfinite(v) ? Significant(v, 10) : ""; }
std::string OrDash(double v, int digits) { return std::isfinite(v) ? Fixed(v, digits) : "-"; }

void WriteCsv(const std::vector<FrameEvaluation>& rows, std::ostream& out) {
  CsvWriter csv(out, {"id", "method", "status", "yaw_deg", "pitch_deg", "roll_deg", "height_m",
                      "lateral_m", "ground_rms_m", "ground_far_m"});
  for (const FrameEvaluation& r : rows) {
    csv << r.id << r.method << (r.ok ? "ok" : "error");
    if (r.ok) {
      for (const PoseParameter p : kAllPoseParameters) csv << Get(r.error, p);
      csv << OrEmpty(r.ground_rms) << OrEmpty(r.ground_far);
    } else {
      for (int k = 0; k < 7; ++k) csv << "";
    }
    csv.EndRow();
  }
}

// The frame and method columns of the text tables; false (the row said so) when not solved.
bool StartRow(const FrameEvaluation& r, std::ostream& out) {
  out << AlignLeft(r.id, 10) << AlignLeft(r.method, 13);
  if (!r.ok) out << "  (not solved)\n";
  return r.ok;
}

void WritePoses(const std::vector<FrameEvaluation>& rows, std::ostream& out) {
  out << "Estimates next to the truth (estimate / truth): angles in degrees, lengths in "
         "metres.\n\n";
  out << AlignLeft("frame", 10) << AlignLeft("method", 13);
  for (const PoseParameter p : kAllPoseParameters) out << AlignRight(PoseParameterName(p), 20);
  out << '\n';
  for (const FrameEvaluation& r : rows) {
    if (!StartRow(r, out)) continue;
    for (const PoseParameter p : kAllPoseParameters) {
      const int digits = IsAngle(p) ? 3 : 4;
      out << AlignRight(Fixed(Get(r.estimate, p), digits) + " / " + Fixed(Get(r.truth, p), digits),
                        20);
    }
    out << '\n';
  }
  out << '\n';
}

void WriteErrors(const std::vector<FrameEvaluation>& rows, const GroundPointOptions& gp,
                 std::ostream& out) {
  out << "Errors against truth (estimate - truth): angles in degrees, lengths in metres.\n"
      << "ground: back-projection error of " << gp.count << " points from " << gp.x_near << " to "
      << gp.x_far << " m ahead (RMS, and at the farthest visible point).\n\n";
  out << AlignLeft("frame", 10) << AlignLeft("method", 13);
  for (const PoseParameter p : kAllPoseParameters) {
    out << AlignRight(PoseParameterName(p), IsAngle(p) ? 10 : 11);
  }
  out << AlignRight("ground", 11) << AlignRight("ground@far", 11) << '\n';
  for (const FrameEvaluation& r : rows) {
    if (!StartRow(r, out)) continue;
    for (const PoseParameter p : kAllPoseParameters) {
      out << (IsAngle(p) ? AlignRight(Fixed(Get(r.error, p), 4), 10)
                         : AlignRight(Fixed(Get(r.error, p), 5), 11));
    }
    out << AlignRight(OrDash(r.ground_rms, 4), 11) << AlignRight(OrDash(r.ground_far, 4), 11)
        << '\n';
  }
}

int RunEvaluate() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_result, "result");
  // evaluate writes nothing but its standard output, which `>> FILE` can point at an input.
  RefuseOutputOverInput({{"--dataset", FLAGS_dataset}, {"--result", FLAGS_result}}, {},
                        /*stdout_is_output=*/true);
  const GroundPointOptions gp = GroundPointsFromFlags();
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const Result result = ReadResultFile(FLAGS_result);
  const Evaluation evaluation = Evaluate(dataset, result, gp, FLAGS_result);
  const std::vector<FrameEvaluation>& rows = evaluation.frames;
  const std::size_t missing = evaluation.not_in_dataset.size();
  if (rows.empty()) {
    throw InputError(
        FLAGS_dataset + ": no frame of the result has a truth pose to compare with" +
        (missing > 0
             ? " (" + std::to_string(missing) + " of its " + std::to_string(result.frames.size()) +
                   " frames are not in the dataset: " + SomeIds(evaluation.not_in_dataset) +
                   "; a result of another dataset?)"
             : std::string()));
  }
  if (missing > 0) {
    LOG(WARNING) << FLAGS_result << ": " << missing << " of its " << result.frames.size()
                 << " frames are not in " << FLAGS_dataset << " ("
                 << SomeIds(evaluation.not_in_dataset) << "): left out of the evaluation";
  }
  // What the estimates do not observe is not their error.
  const std::string x_note =
      evaluation.x_not_observed == 0
          ? ""
          : "X: " + std::to_string(evaluation.x_not_observed) +
                " solved frames have no X of their own (line sets in one direction do not observe "
                "it; the mount model has none): their ground error takes the truth's X, so it "
                "leaves X out.\n";
  const int exit_code = result.summary.failed > 0 ? kExitFramesFailed : kExitOk;
  std::ostream& out = std::cout;
  if (FLAGS_csv) {
    WriteCsv(rows, out);
    if (!x_note.empty()) LOG(INFO) << x_note;
    return exit_code;
  }
  if (FLAGS_poses) {
    WritePoses(rows, out);
  } else {
    WriteErrors(rows, gp, out);
  }
  out << "\nSummary over " << result.summary.ok << " solved frames of " << result.summary.frames
      << " (" << result.summary.failed << " failed";
  if (evaluation.without_truth > 0) out << ", " << evaluation.without_truth << " without truth";
  if (missing > 0) {
    out << ", " << missing << " not in the dataset: " << SomeIds(evaluation.not_in_dataset);
  }
  out << ")\n" << x_note;
  WriteSummaryText(Summarize(rows), out);
  return exit_code;
}

}  // namespace

const std::vector<const char*>& GroundPointFlags() {
  static const std::vector<const char*> flags = {"ground_near", "ground_far"};
  return flags;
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

const Verb& EvaluateVerb() {
  static const Verb verb = [] {
    Verb v = {"evaluate",
              "groundcal evaluate --dataset D --result R [--csv] [--poses]",
              "groundcal evaluate --dataset track.json --result track-result.json",
              {"dataset", "result", "csv", "poses"},
              &RunEvaluate};
    v.flags.insert(v.flags.end(), GroundPointFlags().begin(), GroundPointFlags().end());
    return v;
  }();
  return verb;
}

}  // namespace groundcal::cli
