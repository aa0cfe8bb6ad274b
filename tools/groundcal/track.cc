// groundcal track: the online calibrator (online.h) on frames given one at a time, one estimate
// per frame as a line of JSON (track_estimate.h; dataset-format.md, "Track output"):
//   --dataset D --out R.jsonl          a dataset replayed frame by frame;
//   --images ... --camera --target     a recording through the image front end (detect's flags),
//                                      each frame detected and estimated before the next is read;
//   --stdin --dataset-header H         frames as JSON Lines on standard input (the frame object of
//                                      the dataset format), estimates on standard output, flushed
//                                      per frame; a malformed line is reported with its number
//                                      on stderr and skipped.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/online.h"
#include "groundcal/output_file.h"
#include "groundcal/tables.h"
#include "groundcal/track_estimate.h"
#include "progress.h"

DECLARE_string(images);  // detect.cc
DECLARE_bool(quiet);

namespace {

const groundcal::OnlineOptions kOnlineDefaults{};

std::string TargetSigmaText() {
  std::string text;
  for (const double v : kOnlineDefaults.target_sigma) {
    text += (text.empty() ? "" : ",") + groundcal::Significant(v, 6);
  }
  return text;
}

}  // namespace

DEFINE_bool(stdin, false,
            "track: read frames from standard input, one JSON frame object per line, and write "
            "one estimate per line to standard output (needs --dataset-header)");
DEFINE_string(dataset_header, "",
              "track --stdin: a dataset file for the camera, camera_position and line sets of "
              "the frames (its frames, if any, are not used)");
DEFINE_int32(window, kOnlineDefaults.window, "track: frames in the smoother's window");
DEFINE_int32(min_frames, kOnlineDefaults.min_frames,
             "track: frames used (since the start or a reset) before the mount can be valid");
DEFINE_string(target_sigma, TargetSigmaText(),
              "track: the mount's sigma that valid needs: yaw,pitch,roll (deg),height,lateral "
              "(m)");
DEFINE_double(correlation_time, kOnlineDefaults.correlation_time,
              "track: the body motion's correlation time, s: the mount's sigma is at least its "
              "prior's until twice this is driven, then the motion's RMS times the sigma of an "
              "exponentially correlated motion's mean over the seconds driven");
DEFINE_int32(confirm_frames, kOnlineDefaults.confirm_frames,
             "track: frames in a row a state change needs (hysteresis)");
DEFINE_int32(change_frames, kOnlineDefaults.change_frames,
             "track: the newest frames the change test compares with the mount");
DEFINE_double(change_threshold, kOnlineDefaults.change_threshold,
              "track: the change test's chi2 per observed mount component that counts as the "
              "camera moved");
DEFINE_int32(change_confirm, kOnlineDefaults.change_confirm,
             "track: frames in a row above the threshold before recalibrating");
DEFINE_string(limits, "",
              "track: allowed ranges of the mount, e.g. pitch=-10:-2,height=1:2 (deg, m); a "
              "mount outside them is invalid");

namespace groundcal::cli {
namespace {

// Lines longer than this are refused (a frame of 10^5 points takes ~4 MB).
constexpr std::size_t kMaxLineBytes = std::size_t{64} << 20;

OnlineOptions OnlineOptionsFromFlags() {
  OnlineOptions o;
  RefineOptions refine = RefineOptionsFromFlags();
  refine.model = RefineModel::kMount;  // track's own defaults: the verb's `defaults`
  o.refine = refine;
  o.window = FLAGS_window;
  o.min_frames = FLAGS_min_frames;
  const std::vector<double> target = ParseNumbers(FLAGS_target_sigma, "target-sigma");
  if (target.size() != 5) {
    throw InputError("--target-sigma: give five numbers (yaw,pitch,roll,height,lateral)");
  }
  for (int k = 0; k < 5; ++k) o.target_sigma[k] = target[k];
  o.correlation_time = FLAGS_correlation_time;
  o.confirm_frames = FLAGS_confirm_frames;
  o.change_frames = FLAGS_change_frames;
  o.change_threshold = FLAGS_change_threshold;
  o.change_confirm = FLAGS_change_confirm;
  std::stringstream limits(FLAGS_limits);
  for (std::string item; std::getline(limits, item, ',');) {
    const std::size_t eq = item.find('='), colon = item.find(':', eq == std::string::npos ? 0 : eq);
    const std::optional<PoseParameter> q =
        eq == std::string::npos ? std::nullopt : FindPoseParameter(item.substr(0, eq));
    if (!q || colon == std::string::npos) {
      throw InputError("--limits: '" + item +
                       "' is not NAME=MIN:MAX with NAME one of yaw, pitch, roll, height, lateral");
    }
    MountLimit limit;
    limit.parameter = *q;
    const std::string low = item.substr(eq + 1, colon - eq - 1), high = item.substr(colon + 1);
    if (!low.empty()) limit.min = ParseNumbers(low, "limits").at(0);
    if (!high.empty()) limit.max = ParseNumbers(high, "limits").at(0);
    o.limits.push_back(limit);
  }
  try {
    o.Check();
  } catch (const InputError& e) {
    throw InputError(std::string("track: ") + e.what());
  }
  return o;
}

std::string OutputFolderOf(const std::string& out) {
  const std::filesystem::path folder = std::filesystem::path(out).parent_path();
  return folder.empty() ? "." : folder.string();
}

// What the run says at its end, on stderr.
struct Tally {
  std::size_t frames = 0, used = 0, malformed = 0;
  OnlineEstimate last;
};

void Take(const OnlineEstimate& e, std::ostream& out, Tally* tally, bool flush) {
  out << TrackEstimateJson(e) << '\n';
  if (flush) out.flush();
  // A stream that cannot take the estimates (a full disk, a closed pipe) ends the run: nothing
  // written would be lost silently.
  if (!out) throw Error("cannot write the estimates: the output stream failed");
  ++tally->frames;
  if (e.used) ++tally->used;
  tally->last = e;
}

int Finish(const Tally& t, const std::string& where) {
  LOG(INFO) << "tracked " << t.frames << " frames (" << t.used << " used"
            << (t.malformed ? ", " + std::to_string(t.malformed) + " malformed lines skipped" : "")
            << ") -> " << where;
  if (t.last.mount) {
    const GroundPose& m = *t.last.mount;
    LOG(INFO) << "mount at the last frame: yaw " << m.yaw << " pitch " << m.pitch << " roll "
              << m.roll << " deg, height " << m.height << " lateral " << m.lateral << " m; "
              << TrackStateName(t.last.state)
              << (t.last.state_reason.empty() ? "" : " (" + t.last.state_reason + ")");
  }
  return t.used > 0 ? kExitOk : kExitFramesFailed;
}

// Reads one line of at most kMaxLineBytes into `line`; false at the end of the input. A longer
// line is consumed to its end and `too_long` set.
bool ReadLine(std::istream& in, std::string* line, bool* too_long) {
  line->clear();
  *too_long = false;
  std::streambuf* buffer = in.rdbuf();
  bool any = false;
  for (int c = buffer->sbumpc(); c != std::char_traits<char>::eof(); c = buffer->sbumpc()) {
    any = true;
    if (c == '\n') return true;
    if (line->size() < kMaxLineBytes) {
      line->push_back(static_cast<char>(c));
    } else {
      *too_long = true;
    }
  }
  return any;
}

int RunStdin(const OnlineOptions& options) {
  RequireFlag(FLAGS_dataset_header, "dataset-header");
  const Dataset header = ReadDatasetHeaderFile(FLAGS_dataset_header);
  OnlineCalibrator calibrator(header, options);
  Tally tally;
  std::string line;
  bool too_long = false;
  for (std::size_t number = 1; ReadLine(std::cin, &line, &too_long); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos && !too_long) continue;
    const std::string source = "<stdin>:" + std::to_string(number);
    if (too_long) {
      LOG(WARNING) << source << ": line longer than " << (kMaxLineBytes >> 20) << " MB, skipped";
      ++tally.malformed;
      continue;
    }
    Frame frame;
    try {
      frame = ReadFrameJson(line, source);
    } catch (const InputError& e) {
      LOG(WARNING) << e.what() << "; line skipped";
      ++tally.malformed;
      continue;
    }
    Take(calibrator.Update(frame), std::cout, &tally, /*flush=*/true);
  }
  return Finish(tally, "standard output");
}

int RunTrack() {
  const OnlineOptions options = OnlineOptionsFromFlags();
  if (FLAGS_stdin) {
    if (!FLAGS_dataset.empty() || !FLAGS_images.empty()) {
      throw InputError(
          "--stdin reads the frames from standard input: give no --dataset or "
          "--images (the camera and line sets come from --dataset-header)");
    }
    if (!FLAGS_out.empty()) {
      throw InputError(
          "--stdin writes the estimates to standard output, one line per frame: give "
          "no --out (redirect the output instead)");
    }
    return RunStdin(options);
  }
  RequireFlag(FLAGS_out, "out");
  if (FLAGS_dataset.empty() == FLAGS_images.empty()) {
    throw InputError(
        "track: give one of --dataset, --images (with --camera and --target), or "
        "--stdin");
  }
  Tally tally;
  const bool to_stdout = FLAGS_out == "-";
  // Written whole at the end (a run that fails leaves --out as it was), or to stdout as it goes.
  const auto run = [&](std::ostream& out) {
    if (!FLAGS_dataset.empty()) {
      const Dataset dataset = ReadDatasetFile(FLAGS_dataset);
      OnlineCalibrator calibrator(dataset, options);
      ProgressBar progress("track", dataset.frames.size(), !FLAGS_quiet);
      for (const Frame& frame : dataset.frames) {
        Take(calibrator.Update(frame), out, &tally, to_stdout);
        progress.Update(tally.frames);
      }
      return;
    }
    std::unique_ptr<OnlineCalibrator> calibrator;
    DetectEachFrame(
        // The frames' images relative to where the output goes, as detect writes them.
        to_stdout ? std::string(".") : OutputFolderOf(FLAGS_out), FLAGS_quiet || to_stdout,
        [&](const Detector& detector) {
          calibrator = std::make_unique<OnlineCalibrator>(detector.DatasetHeader(), options);
        },
        [&](FrameDetection&& detection) {
          Take(calibrator->Update(detection.frame), out, &tally, to_stdout);
        });
  };
  if (to_stdout) {
    run(std::cout);
  } else {
    std::vector<FlagPath> inputs = {{"--dataset", FLAGS_dataset}};
    if (!FLAGS_images.empty()) inputs = DetectInputs();
    RefuseOutputOverInput(inputs, {{"--out", FLAGS_out}});
    WriteFileAtomically(FLAGS_out, run);
  }
  return Finish(tally, to_stdout ? "standard output" : FLAGS_out);
}

}  // namespace

const Verb& TrackVerb() {
  static const Verb verb = [] {
    Verb v = {
        "track",
        "groundcal track (--dataset D | --images PATH... --camera CAM --target T) --out "
        "R.jsonl | --stdin --dataset-header H",
        "groundcal track --dataset datasets/examples/undulating_road.json --out road-track.jsonl",
        {"dataset",
         "out",
         "stdin",
         "dataset_header",
         "images",
         "camera",
         "target",
         "every",
         "start",
         "end",
         "whole_image_every",
         "quiet",
         "window",
         "min_frames",
         "target_sigma",
         "correlation_time",
         "confirm_frames",
         "change_frames",
         "change_threshold",
         "change_confirm",
         "limits",
         "loss",
         "loss_scale",
         "pixel_sigma",
         "body_pitch_sigma",
         "body_roll_sigma",
         "body_heave_sigma",
         "heading_sigma",
         "lateral_sigma",
         "threads",
         "max_iterations"},
        &RunTrack,
        "images"};
    // Where the online calibrator's refinement options differ from the batch's (online.h): one
    // step per frame, a heading and a lateral prior.
    // (--model is not track's: always mount.)
    for (VerbDefault& d : RefineDefaultsOf(kOnlineDefaults.refine)) {
      if (std::find(v.flags.begin(), v.flags.end(), d.flag) != v.flags.end()) {
        v.defaults.push_back(std::move(d));
      }
    }
    v.defaults.insert(v.defaults.end(), DetectDefaults().begin(), DetectDefaults().end());
    v.out_may_be_stdout = true;
    return v;
  }();
  return verb;
}

}  // namespace groundcal::cli
