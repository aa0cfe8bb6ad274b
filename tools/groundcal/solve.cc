// groundcal solve: the closed form, frame by frame.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <chrono>
#include <cstddef>

#include "cli.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/output_file.h"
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
  // Frames in, results out, one at a time: the memory does not grow with the recording. The
  // result goes to a temporary that replaces --out only when the whole dataset was read and
  // solved (a file with an error leaves --out as it was).
  std::size_t rejected = 0;
  FailedFrames failed;
  Result rest;  // the counts and time; the frames went to the writer
  WriteFileAtomically(FLAGS_out, [&](std::ostream& out) {
    ResultWriter writer(FLAGS_dataset, "closed_form", out);
    Dataset header;
    double seconds = 0.0;
    ReadDatasetFileFrames(
        FLAGS_dataset, [&](const Dataset& h) { header = h; },
        [&](const Frame& frame) {
          if (frame.rejected) {
            ++rejected;
            return;
          }
          const auto start = std::chrono::steady_clock::now();
          const FrameResult result = SolveFrameResult(header, frame, options);
          seconds +=
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          failed.Add(result);
          writer.Add(result);
        });
    rest.summary.frames = static_cast<int>(writer.frames());
    rest.summary.failed = static_cast<int>(failed.count());
    rest.summary.ok = rest.summary.frames - rest.summary.failed;
    rest.summary.seconds = seconds;
    writer.Finish(rest);
  });
  if (const int code =
          ReportRejectedFrames(rejected, rejected + rest.summary.frames, rest.summary.frames);
      code >= 0) {
    return code;
  }
  failed.Warn();
  LOG(INFO) << "solved " << rest.summary.ok << " of " << rest.summary.frames
            << " frames in closed form (" << rest.summary.failed << " failed) in "
            << rest.summary.seconds << " s -> " << FLAGS_out;
  return rest.summary.failed > 0 ? kExitFramesFailed : kExitOk;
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
