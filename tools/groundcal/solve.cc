// groundcal solve: the closed form, frame by frame.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include "cli.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/result.h"

DEFINE_string(situation, groundcal::SituationName(groundcal::ClosedFormOptions{}.situation),
              "solve: the paper's situation: auto, a (3 lines + vanishing point), b (3 lines), "
              "c (2 lines + vanishing point, known lateral), d (2 lines, known lateral), "
              "e (six ground points)");
DEFINE_string(multi_set, groundcal::MultiSetModeName(groundcal::ClosedFormOptions{}.multi_set),
              "solve: several line sets in one frame: all (together) or best (the rotation "
              "of the set with the most lines)");
DEFINE_bool(reject_outliers, groundcal::ClosedFormOptions{}.reject_outliers,
            "solve: fit each image line by consensus, leaving gross outliers out");
DEFINE_double(outlier_threshold, groundcal::ClosedFormOptions{}.outlier_threshold,
              "solve: distance (px) within which a point supports a line when rejecting "
              "outliers");

namespace groundcal::cli {
namespace {

int RunSolve() {
  RequireFlag(FLAGS_dataset, "dataset");
  RequireFlag(FLAGS_out, "out");
  RefuseOutputOverInput({{"--dataset", FLAGS_dataset}}, {{"--out", FLAGS_out}});
  ClosedFormOptions options;
  options.situation = ParseSituation(FLAGS_situation);
  options.multi_set = ParseMultiSetMode(FLAGS_multi_set);
  options.reject_outliers = FLAGS_reject_outliers;
  options.outlier_threshold = FLAGS_outlier_threshold;
  options.Check();
  const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
  const Result result = SolveDataset(dataset, options, FLAGS_dataset);
  WriteResultFile(result, FLAGS_out);
  if (const int code = ReportRejectedFrames(dataset, result); code >= 0) return code;
  WarnAboutFailedFrames(result);
  LOG(INFO) << "solved " << result.summary.ok << " of " << result.summary.frames
            << " frames in closed form (" << result.summary.failed << " failed) in "
            << result.summary.seconds << " s -> " << FLAGS_out;
  return result.summary.failed > 0 ? kExitFramesFailed : kExitOk;
}

}  // namespace

const Verb& SolveVerb() {
  static const Verb verb = {
      "solve",
      "groundcal solve --dataset D --out R [--situation auto|a|b|c|d|e] [--multi-set all|best] "
      "[--reject-outliers]",
      "groundcal solve --dataset track.json --out track-result.json",
      {"dataset", "out", "situation", "multi_set", "reject_outliers", "outlier_threshold"},
      &RunSolve};
  return verb;
}

}  // namespace groundcal::cli
