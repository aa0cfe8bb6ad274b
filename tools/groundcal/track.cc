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
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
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
DEFINE_string(process_noise, "",
              "track: the mount's random walk, yaw,pitch,roll (deg/sqrt(s)),height,lateral "
              "(m/sqrt(s)), so that what the frames that left the window said is forgotten; "
              "empty: from the drive, so that the prior holds about --memory seconds of its "
              "frames' information");
DEFINE_double(memory, kOnlineDefaults.memory,
              "track: the seconds of the drive the mount's prior holds with the drive's own "
              "process noise (empty --process-noise)");
DEFINE_int32(confirm_frames, kOnlineDefaults.confirm_frames,
             "track: frames in a row a state change needs (hysteresis)");
DEFINE_int32(change_frames, kOnlineDefaults.change_frames,
             "track: the newest frames the change test compares with the mount");
DEFINE_double(change_threshold, kOnlineDefaults.change_threshold,
              "track: the change test's z^2 (one mount component's sum of the newest frames' "
              "scores over its sigma, squared) that counts as the camera moved, at least");
DEFINE_double(change_calibration, kOnlineDefaults.change_calibration,
              "track: the change test's threshold is also at least this times the 99th "
              "percentile of the drive's own z^2 so far (0: off)");
DEFINE_double(detect_seconds, kOnlineDefaults.detect_seconds,
              "track: > 0: valid also needs that a change of 3 target sigma in any observed "
              "mount component would be reported within this many seconds at the drive's body "
              "motion (0: off)");
DEFINE_int32(change_confirm, kOnlineDefaults.change_confirm,
             "track: frames in a row above the threshold before recalibrating");
DEFINE_double(max_time_gap, 10.0,
              "track --stdin: a frame whose time lies more than this many seconds after or before "
              "the last frame's is skipped as a clock's jump, unless 3 frames in a row go on from "
              "it (a pause, a clock set back): the third is then taken and the stream goes on "
              "from it (after a jump back the calibration starts again)");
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
  o.change_calibration = FLAGS_change_calibration;
  o.detect_seconds = FLAGS_detect_seconds;
  o.memory = FLAGS_memory;
  if (!FLAGS_process_noise.empty()) {
    const std::vector<double> noise = ParseNumbers(FLAGS_process_noise, "process-noise");
    if (noise.size() != 5) {
      throw InputError("--process-noise: give five numbers (yaw,pitch,roll,height,lateral)");
    }
    o.process_noise.emplace();
    for (int k = 0; k < 5; ++k) (*o.process_noise)[k] = noise[k];
  }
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
  std::size_t frames = 0, used = 0, malformed = 0, jumped = 0;
  bool any_line = false;  // --stdin: a line that is not blank
  OnlineEstimate last;
};

// track --stdin's guard against a clock's jump: a frame whose time lies more than `max_gap` s
// from the last frame's taken is skipped, so that one bad time (1e9) does not make every later
// frame "before the last" (the calibrator refuses times that decrease). A real jump (a pause in
// the stream, a clock set back) is told from a glitch by the frames after it: when kConfirm
// frames in a row go on from the jump (each at most `max_gap` s after the one before), the last
// of them is taken and the stream goes on from its time; after a jump back the calibration
// starts again (its frames must come in time order). Frames without a time are not looked at.
class TimeJumpGuard {
 public:
  static constexpr int kConfirm = 3;
  enum class Verdict { kTake, kSkip, kRestart };
  explicit TimeJumpGuard(double max_gap) : max_gap_(max_gap) {}

  // kSkip with the reason in `why`; kRestart: take the frame into a new calibration.
  Verdict Check(const Frame& frame, std::string* why) {
    if (!frame.time) return Verdict::kTake;
    const double t = *frame.time;
    if (!last_ || std::abs(t - *last_) <= max_gap_) {
      // In step (a small step back is the calibrator's to refuse); a jump before was a glitch.
      run_ = 0;
      if (!last_ || t > *last_) last_ = t;
      return Verdict::kTake;
    }
    const bool forward = t > *last_;
    if (run_ > 0 && run_forward_ == forward && t >= run_last_ && t <= run_last_ + max_gap_) {
      ++run_;
    } else {
      run_ = 1;
      run_forward_ = forward;
    }
    run_last_ = t;
    const std::string from = Significant(*last_, 10);
    if (run_ < kConfirm) {
      *why = "frame " + frame.id + ": time " + Significant(t, 10) + " s is " +
             Significant(std::abs(t - *last_), 10) + " s " + (forward ? "after" : "before") +
             " the last frame's " + from + " s, more than --max-time-gap " +
             Significant(max_gap_, 10) + " s: skipped as a clock's jump (" +
             std::to_string(kConfirm) + " frames in a row that go on from it are a real jump)";
      return Verdict::kSkip;
    }
    last_ = t;
    run_ = 0;
    LOG(WARNING) << "frame " << frame.id << ": the stream's time jumped "
                 << (forward ? "" : "back ") << "from " << from << " s to " << Significant(t, 10)
                 << " s (" << kConfirm << " frames in a row); "
                 << (forward ? "it goes on from there" : "the calibration starts again");
    return forward ? Verdict::kTake : Verdict::kRestart;
  }

 private:
  double max_gap_;
  std::optional<double> last_;  // the last time taken
  int run_ = 0;                 // frames in a row past the gap that follow each other
  bool run_forward_ = true;
  double run_last_ = 0.0;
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
            << (t.jumped ? ", " + std::to_string(t.jumped) + " frames skipped for a time jump" : "")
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

// Standard input as track --stdin reads it: InputError (exit 2) for one that cannot be read as a
// stream of lines (closed, a directory).
void CheckStandardInput() {
  struct stat st {};
  if (::fstat(STDIN_FILENO, &st) != 0) {
    throw InputError(std::string("track --stdin: cannot read standard input: ") +
                     std::strerror(errno) + " (pipe the frames in, one JSON object per line)");
  }
  if (S_ISDIR(st.st_mode)) {
    throw InputError(
        "track --stdin: standard input is a directory, not a stream of frames (pipe the frames "
        "in, one JSON object per line)");
  }
}

int RunStdin(const OnlineOptions& options) {
  RequireFlag(FLAGS_dataset_header, "dataset-header");
  if (!(FLAGS_max_time_gap > 0.0)) throw InputError("--max-time-gap: give a number of seconds > 0");
  CheckStandardInput();
  const Dataset header = ReadDatasetHeaderFile(FLAGS_dataset_header);
  auto calibrator = std::make_unique<OnlineCalibrator>(header, options);
  TimeJumpGuard guard(FLAGS_max_time_gap);
  Tally tally;
  std::string line;
  bool too_long = false;
  for (std::size_t number = 1; ReadLine(std::cin, &line, &too_long); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos && !too_long) continue;
    tally.any_line = true;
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
    std::string jump;
    switch (guard.Check(frame, &jump)) {
      case TimeJumpGuard::Verdict::kSkip:
        LOG(WARNING) << source << ": " << jump;
        ++tally.jumped;
        continue;
      case TimeJumpGuard::Verdict::kRestart:
        calibrator = std::make_unique<OnlineCalibrator>(header, options);
        break;
      case TimeJumpGuard::Verdict::kTake:
        break;
    }
    Take(calibrator->Update(frame), std::cout, &tally, /*flush=*/true);
  }
  if (std::cin.bad() || std::ferror(stdin) != 0) {
    throw InputError(std::string("track --stdin: cannot read standard input: ") +
                     (errno != 0 ? std::strerror(errno) : "a read error") + " (after " +
                     std::to_string(tally.frames) + " frames)");
  }
  if (!tally.any_line) {
    LOG(WARNING) << "track --stdin: standard input ended before any frame (it was empty): "
                    "nothing to track; give one JSON frame object per line";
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
      // Frame by frame as the file is read: the memory does not grow with the recording. A file
      // that breaks the dataset's rules is refused (exit 2) when it has been read, --out as it
      // was (what went to standard output stays).
      std::unique_ptr<OnlineCalibrator> calibrator;
      ProgressBar progress("track", std::nullopt, !FLAGS_quiet);
      ReadDatasetFileFrames(
          FLAGS_dataset,
          [&](const Dataset& header) {
            calibrator = std::make_unique<OnlineCalibrator>(header, options);
          },
          [&](const Frame& frame) {
            Take(calibrator->Update(frame), out, &tally, to_stdout);
            progress.Update(tally.frames);
          });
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
         "process_noise",
         "memory",
         "change_threshold",
         "change_calibration",
         "detect_seconds",
         "change_confirm",
         "max_time_gap",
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
