// What the verbs of the groundcal command line share: the exit codes, the verb table's entry,
// the flag parser and the helpers that turn flags into options.
#pragma once

#include <gflags/gflags.h>
#include <sys/stat.h>

#include <functional>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "groundcal/calibration_file.h"
#include "groundcal/camera.h"
#include "groundcal/dataset.h"
#include "groundcal/detect.h"
#include "groundcal/metrics.h"
#include "groundcal/output_file.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "groundcal/views.h"
#include "guard.h"  // the exit codes

// Every verb but simulate reads a dataset and writes somewhere (flags.cc).
DECLARE_string(dataset);
DECLARE_string(out);

namespace groundcal::cli {

// A verb's own default of a flag, where it is not the flag's (the options struct's that the flag
// sets): calibrate's --model mount, track's --max-iterations 1. Declared once, in the verb's
// `defaults`: ParseVerbFlags makes `value` the flag's default before it reads the arguments (so
// FLAGS_NAME holds it unless the flag is given, and FlagIsSet stays false), and --help prints it.
struct VerbDefault {
  std::string flag;  // the gflags name: "max_iterations"
  // The value as a command line would give it; empty where the default is a rule that `note`
  // says ("true when the target gives an offset_sigma"), not one value.
  std::string value;
  // What --help says after the value: "every core"; where the input decides, how.
  std::string note;
};

struct Verb {
  const char* name;
  const char* usage;    // one line, as in `groundcal --help`
  const char* example;  // a command that works
  // The gflags names the verb takes, in the order its --help lists them.
  std::vector<const char*> flags;
  // After the flags are set; returns the exit code, or throws (RunGuarded in guard.h: Error
  // exits 2, anything else 3).
  int (*run)();
  // The flag whose list the arguments that are not flags extend (detect: the paths after
  // `--images`, as a shell's glob gives them), or nullptr: such an argument is refused.
  const char* positional = nullptr;
  // The verb's own defaults (VerbDefault), at most one per flag.
  std::vector<VerbDefault> defaults = {};
  // `--out -` writes to standard output (track); for the other verbs ParseVerbFlags refuses it
  // (and `--debug-dir -`), never writing a file named "-".
  bool out_may_be_stdout = false;
};

// One per file, in tools/groundcal/VERB.cc.
const Verb& SimulateVerb();
const Verb& SolveVerb();
const Verb& RefineVerb();
const Verb& CompareVerb();
const Verb& EvaluateVerb();
const Verb& RenderVerb();
const Verb& DetectVerb();
const Verb& CalibrateVerb();
const Verb& OverlayVerb();
const Verb& BevVerb();
const Verb& ReportVerb();
const Verb& TrackVerb();
const Verb& ExportVerb();

// Sets the verb's flags from argv[2...] (argv[1] is the verb); see flags.cc. Returns nullopt
// when the verb is to run, or the exit code: kExitOk after printing the verb's help (--help,
// -h, --helpfull), kExitBadInput after saying on stderr what is wrong with an argument.
std::optional<int> ParseVerbFlags(const Verb& verb, int argc, char** argv);
// The command line ParseVerbFlags was given (program, verb, arguments), quoted for a shell.
const std::string& CommandLine();
// The arguments that ParseVerbFlags took as the verb's `positional` flag's, in order.
const std::vector<std::string>& PositionalArguments();
// Usage, example, and each flag with its description and the default this verb uses: the
// verb's own (VerbDefault: "(default: VALUE; NOTE)", "(without it: NOTE)" for a rule) or the
// flag's ("(default: VALUE)"; nothing for an empty string).
void PrintVerbHelp(const Verb& verb, std::ostream& out);

// The number a flag's text (or one item of its list) spells, whole; nullopt otherwise.
std::optional<double> ParseNumber(const std::string& text);
// The shortest text of `value` that reads back to it (0.03 as "0.03", not gflags' %.17g).
std::string ShortestText(double value);
// The comma-separated numbers of a flag's text ("1,0.3,0.75"); throws InputError "--FLAG: 'x'
// is not a number".
std::vector<double> ParseNumbers(const std::string& text, const char* flag);

// Throws InputError "--FLAG is required" when `value` is empty.
void RequireFlag(const std::string& value, const char* flag);

// A file a verb reads or writes, and the flag that names it ("--dataset").
struct FlagPath {
  std::string flag;
  std::string path;
};
// Throws InputError when an output is one of the inputs: the same file by identity (device and
// inode, so `./d.json`, symbolic and hard links are caught), not by spelling. With
// `stdout_is_output`, standard output redirected to a file counts as an output too
// (`>> d.json`). Outputs that do not exist yet, and those that are not regular files
// (/dev/null), are not the same as anything. Called before anything is read or written.
void RefuseOutputOverInput(const std::vector<FlagPath>& inputs,
                           const std::vector<FlagPath>& outputs, bool stdout_is_output = false);
// The same check for a verb that names its outputs one by one (a folder's files: detect's
// --debug-dir, calibrate's folder, render's): the inputs identified once, then each output
// refused when it is one of them, or, with Claim, when another output is the same file (by its
// path with the folders' links resolved: it need not exist yet). Before anything is written.
class OutputCheck {
 public:
  explicit OutputCheck(const std::vector<FlagPath>& inputs);
  // More inputs, for the outputs checked from now on (the image files, once they are listed).
  void AddInputs(const std::vector<FlagPath>& inputs);
  // Throws InputError "FLAG PATH is the same file as FLAG PATH: refusing to write over an input".
  void RefuseInput(const FlagPath& out) const;
  void RefuseInput(const struct stat& out, const std::string& what) const;
  // RefuseInput, then InputError when an output claimed before is the same file.
  void Claim(const FlagPath& out);

 private:
  std::map<std::pair<dev_t, ino_t>, FlagPath> inputs_;  // by device and inode
  std::map<std::string, FlagPath> outputs_;             // by resolved path
};
// The reasons of the first failed frames, on stderr.
void WarnAboutFailedFrames(const Result& result);
// The same for frames solved one by one: the first reasons kept, the others counted.
class FailedFrames {
 public:
  void Add(const FrameResult& frame);
  std::size_t count() const { return count_; }
  void Warn() const;

 private:
  static constexpr std::size_t kShown = 10;
  std::vector<std::string> first_;
  std::size_t count_ = 0;
};
// Says how many frames of `dataset` are marked `rejected` (left out by solve and refine), and
// returns kExitFramesFailed with a message when `result` has no frame at all (every frame was
// rejected), else -1.
int ReportRejectedFrames(const Dataset& dataset, const Result& result);
// The same from the counts: `rejected` of the dataset's `frames`, `solved` in the result.
int ReportRejectedFrames(std::size_t rejected, std::size_t frames, std::size_t solved);

// Whether the user gave the flag (not its default).
bool FlagIsSet(const char* name);

// detect's flags (detect.cc), which calibrate takes too: --images and the arguments after the
// flags, checked with --camera and --target (throws InputError "--images is required"...); the
// files they name, for RefuseOutputOverInput.
std::vector<std::string> DetectImagePaths();
std::vector<FlagPath> DetectInputs();
// Each image file of `dataset` (its frames' `image` relative to `relative_to`; not a video's
// frames), as inputs ("the image") for OutputCheck.
std::vector<FlagPath> ImageFilesOf(const Dataset& dataset, const std::string& relative_to);
// The defaults of detect's flags that are a rule, not a value (--end: to the end of the video),
// for every verb that takes them.
const std::vector<VerbDefault>& DetectDefaults();
// Detects the target in every frame of the images (a progress bar unless --quiet) and selects
// the frames: a dataset whose frames' `image` is relative to `relative_to`. The --debug-dir files
// go into `debug` when given (not committed), each claimed in `outputs` (when given) as its frame
// comes, so that one that is an input or another output stops the run before anything is
// written; `camera_used` receives the camera read.
Dataset DetectFromFlags(const std::string& relative_to, OutputFolder* debug,
                        CameraIntrinsics* camera_used = nullptr, OutputCheck* outputs = nullptr);
// The detection of DetectFromFlags frame by frame, for a verb that takes each frame as it comes
// (track): `start` gets the detector (its dataset header) before the first frame, `each` every
// frame's detection in order (segments included), with its image and time. No frame selection
// over the sequence (it needs the whole recording). A progress bar unless `quiet`.
void DetectEachFrame(const std::string& relative_to, bool quiet,
                     const std::function<void(const Detector&)>& start,
                     const std::function<void(FrameDetection&&)>& each,
                     CameraIntrinsics* camera_used = nullptr);
// "  ID: reason" for the first `shown` refused frames of `dataset`, then "... and N more".
std::string RefusedFramesText(const Dataset& dataset, std::size_t shown);

// The pictures' flags (views.cc: --bev-near, --bev-far, --bev-half-width, --bev-resolution,
// --pictures-every), which calibrate takes too, and the options they give (checked).
const std::vector<const char*>& ViewFlags();
ViewOptions ViewOptionsFromFlags();
// The pictures' flags' defaults that are a rule (--pictures-every: kDefaultPictures frames spread
// over the recording...), for every verb that takes them.
const std::vector<VerbDefault>& ViewDefaults();
// A verb that draws a dataset and a result into a folder (overlay, bev, report): --dataset,
// --result, --out, the pictures' flags and --quiet.
Verb PictureVerb(const char* name, const char* usage, const char* example, int (*run)());
enum class ViewKind { kOverlay, kBirdsEye };
// Frames drawn without --pictures-every: all of a recording of up to this many, else every
// ceil(n / kDefaultPictures)-th, and every frame that was refused or could not be solved. 20 of
// a 300-frame drive: every 15th, 0.5 s apart at 30 fps, enough to see a calibration at a glance,
// and less time than the detection (a picture of each kind takes ~40 ms of a core and ~1.5 MB;
// 50 of each took twice detection's time on 300 frames, 25 as long).
constexpr std::size_t kDefaultPictures = 20;
// The indices of the frames to draw, ascending: every --pictures-every-th (none for 0), or
// without the flag kDefaultPictures spread over the recording with every refused or unsolved
// frame (`result`'s) as well.
std::vector<std::size_t> PictureFrames(const Dataset& dataset, const Result& result);
// Throws InputError when a frame of `result` is not a frame of `dataset` (a result of another
// dataset: "R: none of its frames is a frame of the dataset (50 frames; D has 4; ...)", or "R: 46
// of its frames are not frames of the dataset (...)"); warns when frames of the dataset that are
// not rejected are missing from the result (drawn without a pose). overlay, bev and report call
// it after reading their two files.
void CheckResultOfDataset(const Dataset& dataset, const std::string& dataset_path,
                          const Result& result, const std::string& result_path);
// The overlays (every frame of PictureFrames) or bird's-eye views (those `result` solved) into
// the folder `out`, written whole, as ID.png; the images relative to the folder of
// `dataset_path`. Returns how many were written.
int WriteViews(const Dataset& dataset, const std::string& dataset_path, const Result& result,
               const std::string& out, ViewKind kind, const ViewOptions& options);

// calibrate's defaults (calibrate.cc), where they are not the flags' own: the refinement's
// (CalibrationDefaults), the target's offset_sigma for --estimate-offsets, detect's and the
// pictures' rules. The one table of them: --help prints it, ParseVerbFlags makes its values the
// flags' defaults, RunCalibrate applies its rules (a default the target decides says so here).
const std::vector<VerbDefault>& CalibrateDefaults();
// The library's CalibrationFromResult (calibration_file.h) with this program's version and command
// line (calibrate.cc).
Calibration CalibrationOfRun(const Dataset& dataset, const Result& refined,
                             const CameraIntrinsics& camera);
// The report (report.cc): report.html (opens in a browser from the folder, no server) and
// report.md in `out`, with plots/ (matplotlib, through tools/report/report_plots.py; left out with
// a warning, and said in the report, where python3 or matplotlib is missing): the answer `c`
// first, then the pose per frame with its sigma bands, the residual histogram, the refused frames
// by reason, and each frame's overlay and bird's-eye view (out/overlays, out/bev: written here
// unless `views_written`). `result_path` is `result`'s file.
void WriteReport(const Dataset& dataset, const std::string& dataset_path, const Result& result,
                 const std::string& result_path, const Calibration& c, const std::string& out,
                 bool views_written, const ViewOptions& views);

// The refinement's flags (refine.cc), which compare takes too, and the options they give
// (checked: throws InputError).
const std::vector<const char*>& RefineFlags();
RefineOptions RefineOptionsFromFlags();
// The refinement's flags as `options` would set them, one VerbDefault per flag whose text differs
// from the flag's own default (RefineOptions{}'s): the defaults of a verb that refines with other
// options (calibrate: CalibrationDefaults(), track: OnlineOptions{}.refine).
std::vector<VerbDefault> RefineDefaultsOf(const RefineOptions& options);
// Refine(), or, when the refinement cannot run on this dataset (DegenerateError), a result in
// which every frame failed for that reason. `source` names the dataset in messages.
Result RefineOrFailedFrames(const Dataset& dataset, const RefineOptions& options,
                            const std::string& source);

// --ground_near, --ground_far (evaluate.cc), which compare takes too, and the ground points
// they give (checked: throws InputError).
const std::vector<const char*>& GroundPointFlags();
GroundPointOptions GroundPointsFromFlags();

}  // namespace groundcal::cli
