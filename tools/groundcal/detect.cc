// groundcal detect: the target's markings (or chessboard) found in images or a video, written
// as a dataset with `image` in every frame and `rejected` where a frame cannot be used.
//
// Everything is read and detected first, then selected (SelectFrames) and written: the dataset
// whole (WriteDatasetFile, atomic) and the --debug-dir folder whole (OutputFolder), so that a
// run that fails (exit 2: an unreadable file, an image of another size, a video cut short)
// writes nothing.
#include "groundcal/detect.h"

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cstddef>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "groundcal/camera.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/image_source.h"
#include "groundcal/output_file.h"
#include "groundcal/target.h"
#include "progress.h"

DEFINE_string(images, "",
              "detect: the images: a directory (its png/jpg/jpeg/bmp/tif/tiff/pgm/ppm files by "
              "name), a glob ('frames/*.png'), image files, or one video; comma-separated, and "
              "the arguments after the flags");
DEFINE_string(camera, "",
              "detect, calibrate, track, export (camera_info): the camera file: OpenCV "
              "calibration YAML/XML, ROS camera_info YAML, or a dataset's camera object (JSON)");
DEFINE_string(target, "",
              "detect: the target file (groundcal-target JSON: line sets or a chessboard)");
DEFINE_int32(every, groundcal::ImageSourceOptions{}.every,
             "detect: every N-th video frame (or image) from the first");
DEFINE_double(start, groundcal::ImageSourceOptions{}.start,
              "detect: video: the first frame's time, s");
DEFINE_double(end, 0.0, "detect: video: read the frames before this time, s");
DEFINE_string(debug_dir, "",
              "detect: a folder for ID.json per frame: the segments, each set's vanishing ray, "
              "the lines' points, the reason a frame is refused");
DEFINE_bool(quiet, false, "detect: no progress bar (it shows on a terminal only, after 1 s)");
DEFINE_int32(whole_image_every, groundcal::SequenceDetector::kWholeImageEvery,
             "detect: search the whole image every N-th frame; the frames between, only in bands "
             "around the last used frame's lines (1: every frame whole, with its segments for "
             "--debug-dir)");

namespace groundcal::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

// --images and the arguments after the flags. A --images value that names an existing path is
// one path, commas and all; otherwise it is split at its commas.
std::vector<std::string> ImagePaths() {
  std::vector<std::string> paths;
  const std::string& value = FLAGS_images;
  std::error_code ec;
  if (!value.empty() && (fs::exists(value, ec) || value.find(',') == std::string::npos)) {
    paths.push_back(value);
  } else if (!value.empty()) {
    std::size_t begin = 0;
    while (begin <= value.size()) {
      const std::size_t comma = std::min(value.find(',', begin), value.size());
      if (comma > begin) paths.push_back(value.substr(begin, comma - begin));
      begin = comma + 1;
    }
  }
  for (const std::string& a : PositionalArguments()) paths.push_back(a);
  return paths;
}

json Pixel(const Eigen::Vector2d& p) { return json::array({p.x(), p.y()}); }

const char* SideName(EdgeSide side) {
  switch (side) {
    case EdgeSide::kLower:
      return "lower";
    case EdgeSide::kUpper:
      return "upper";
    case EdgeSide::kLine:
      break;
  }
  return "line";
}

// What --debug-dir keeps of one frame.
std::string DebugJson(const FrameDetection& detection, const std::vector<DetectionLineSet>& sets) {
  const Frame& frame = detection.frame;
  json out = json::object();
  out["id"] = frame.id;
  if (frame.image) out["image"] = *frame.image;
  if (frame.time) out["time"] = *frame.time;
  out["rejected"] = frame.rejected ? json(*frame.rejected) : json(nullptr);
  // "bands": searched for only near the previous frame's lines (no segments); "image": the
  // whole image.
  out["search"] = detection.band_search ? "bands" : "image";
  json segments = json::array();
  for (const DetectedSegment& s : detection.segments) {
    json segment = {{"a", Pixel(s.a)}, {"b", Pixel(s.b)}};
    const bool in_set = s.set >= 0 && static_cast<std::size_t>(s.set) < sets.size();
    segment["set"] = in_set ? json(sets[s.set].set.name) : json(nullptr);
    segment["line"] = in_set && s.line >= 0 ? json(s.line) : json(nullptr);
    segments.push_back(segment);
  }
  out["segments"] = segments;
  json line_sets = json::array();
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const DetectionLineSet& set = sets[k];
    json entry = {{"name", set.set.name}};
    const bool has_ray = k < detection.vanishing_rays.size() && detection.vanishing_rays[k];
    entry["vanishing_ray"] =
        has_ray
            ? json::array({(*detection.vanishing_rays[k]).x(), (*detection.vanishing_rays[k]).y(),
                           (*detection.vanishing_rays[k]).z()})
            : json(nullptr);
    json lines = json::array();
    for (const LineObservation& line : frame.lines) {
      if (line.set != set.set.name) continue;
      json l = {{"index", line.index}};
      if (line.index >= 0 && static_cast<std::size_t>(line.index) < set.lines.size()) {
        const DetectionLine& d = set.lines[line.index];
        l["target_line"] = d.target_line;
        l["side"] = SideName(d.side);
        l["offset"] = set.set.offsets[line.index];
      }
      json points = json::array();
      for (const Eigen::Vector2d& p : line.points) points.push_back(Pixel(p));
      l["points"] = points;
      lines.push_back(l);
    }
    entry["lines"] = lines;
    line_sets.push_back(entry);
  }
  out["line_sets"] = line_sets;
  return out.dump() + "\n";
}

}  // namespace

bool FlagIsSet(const char* name) {
  gflags::CommandLineFlagInfo info;
  return gflags::GetCommandLineFlagInfo(name, &info) && !info.is_default;
}

std::vector<std::string> DetectImagePaths() {
  std::vector<std::string> paths = ImagePaths();
  if (paths.empty()) throw InputError("--images is required");
  RequireFlag(FLAGS_camera, "camera");
  RequireFlag(FLAGS_target, "target");
  return paths;
}

std::vector<FlagPath> DetectInputs() {
  std::vector<FlagPath> inputs = {{"--camera", FLAGS_camera}, {"--target", FLAGS_target}};
  for (const std::string& p : ImagePaths()) inputs.push_back({"--images", p});
  return inputs;
}

void DetectEachFrame(const std::string& relative_to, bool quiet,
                     const std::function<void(const Detector&)>& start,
                     const std::function<void(FrameDetection&&)>& each,
                     CameraIntrinsics* camera_used) {
  // Freed frame buffers kept for the next frame: the whole-image search 4x faster. (Here, not
  // in main: it raises the memory a verb needs to start by the heap's top pad, and the other
  // verbs gain nothing.)
  KeepFrameBuffersAllocated();
  const std::vector<std::string> paths = DetectImagePaths();
  if (FLAGS_whole_image_every < 1) {
    throw InputError("--whole-image-every " + std::to_string(FLAGS_whole_image_every) +
                     ": must be 1 or more");
  }
  const CameraIntrinsics camera = ReadCameraFile(FLAGS_camera);
  if (camera_used) *camera_used = camera;
  const Target target = ReadTargetFile(FLAGS_target);
  DetectionLineSets(target, FLAGS_target);  // edges that collide, named by the file
  const Detector detector(camera, target);
  start(detector);

  ImageSourceOptions options;
  options.every = FLAGS_every;
  options.start = FLAGS_start;
  if (FlagIsSet("end")) options.end = FLAGS_end;
  options.relative_to = relative_to;
  options.width = camera.width;  // checked on each header, before the image is decoded
  options.height = camera.height;
  options.size_of = "the camera's (" + FLAGS_camera + ")";
  ImageSource source(paths, options);

  ProgressBar progress("detect", source.size(), !quiet);
  SequenceDetector sequence(detector, FLAGS_whole_image_every);
  SourceFrame frame;
  std::size_t done = 0;
  while (source.Next(frame)) {
    FrameDetection detection;
    if (frame.rejected) {
      detection.frame.id = frame.id;
      detection.frame.rejected = frame.rejected;
      detection.vanishing_rays.resize(detector.line_sets().size());
    } else {
      detection = sequence.Next(*frame.grey, frame.id);  // of the camera's size (ImageSource)
    }
    detection.frame.image = frame.image;
    detection.frame.time = frame.time;
    each(std::move(detection));
    progress.Update(++done);
  }
  progress.Finish();
}

std::vector<FlagPath> ImageFilesOf(const Dataset& dataset, const std::string& relative_to) {
  std::vector<FlagPath> files;
  for (const Frame& f : dataset.frames) {
    if (!f.image || ImageSource::IsVideoFrame(*f.image)) continue;
    const fs::path image(*f.image);
    files.push_back({"the image", (image.is_absolute() ? image : relative_to / image).string()});
  }
  return files;
}

Dataset DetectFromFlags(const std::string& relative_to, OutputFolder* debug,
                        CameraIntrinsics* camera_used, OutputCheck* outputs) {
  std::vector<FrameDetection> detections;
  Dataset dataset;
  std::vector<DetectionLineSet> line_sets;
  DetectEachFrame(
      relative_to, FLAGS_quiet,
      [&](const Detector& detector) {
        dataset = detector.DatasetHeader();
        line_sets = detector.line_sets();
      },
      [&](FrameDetection&& detection) {
        // The segments are for --debug-dir only: a long video is not held twice over.
        if (!debug) std::vector<DetectedSegment>().swap(detection.segments);
        if (debug && outputs) {
          outputs->Claim({"--debug-dir", debug->PathOf(detection.frame.id + ".json")});
        }
        detections.push_back(std::move(detection));
      },
      camera_used);
  SelectFrames(detections);

  if (debug) {
    for (const FrameDetection& d : detections) {
      debug->Write(d.frame.id + ".json", DebugJson(d, line_sets));
    }
  }
  dataset.frames.reserve(detections.size());
  for (FrameDetection& d : detections) dataset.frames.push_back(std::move(d.frame));
  return dataset;
}

std::string RefusedFramesText(const Dataset& dataset, std::size_t shown) {
  std::string text;
  std::size_t refused = 0;
  for (const Frame& f : dataset.frames) {
    if (!f.rejected) continue;
    if (refused++ < shown) text += "  " + f.id + ": " + *f.rejected + "\n";
  }
  if (refused > shown) text += "  ... and " + std::to_string(refused - shown) + " more\n";
  return text;
}

namespace {

int RunDetect() {
  DetectImagePaths();
  RequireFlag(FLAGS_out, "out");
  RefuseOutputOverInput(DetectInputs(), {{"--out", FLAGS_out}});
  const fs::path out_folder = fs::path(FLAGS_out).parent_path();
  const std::string relative_to = out_folder.empty() ? "." : out_folder.string();
  // Before the images are read (minutes, for a long video), not when the dataset is written.
  std::error_code ec;
  if (!fs::is_directory(relative_to, ec)) {
    throw InputError(FLAGS_out + ": cannot write: no folder " + relative_to);
  }
  std::optional<OutputFolder> debug;
  if (!FLAGS_debug_dir.empty()) debug.emplace(FLAGS_debug_dir);
  // Each debug file against the inputs and the dataset (an image camera.jpg beside --camera
  // camera.json, the debug folder that folder), as its frame comes.
  OutputCheck outputs(DetectInputs());
  outputs.Claim({"--out", FLAGS_out});

  // The debug files into the folder's hidden staging area, the dataset, then the folder put in
  // place: a failure on the way leaves neither.
  const Dataset dataset =
      DetectFromFlags(relative_to, debug ? &*debug : nullptr, nullptr, &outputs);
  WriteDatasetFile(dataset, FLAGS_out);
  if (debug) debug->Commit();
  std::size_t used = 0;
  for (const Frame& f : dataset.frames) used += f.rejected ? 0 : 1;
  const std::size_t refused = dataset.frames.size() - used;
  if (used == 0) {
    std::cerr << "groundcal detect: no frame is usable: all " << dataset.frames.size()
              << " refused\n"
              << RefusedFramesText(dataset, dataset.frames.size());
    return kExitFramesFailed;
  }
  std::size_t shown = 0;
  for (const Frame& f : dataset.frames) {
    if (f.rejected && shown++ < 10) LOG(WARNING) << f.id << ": " << *f.rejected;
  }
  if (refused > 10) LOG(WARNING) << "... and " << refused - 10 << " more frames refused";
  LOG(INFO) << "detected the target in " << used << " of " << dataset.frames.size() << " frames ("
            << refused << " refused) -> " << FLAGS_out;
  return kExitOk;
}

}  // namespace

const std::vector<VerbDefault>& DetectDefaults() {
  static const std::vector<VerbDefault> defaults = {{"end", "", "to the end of the video"}};
  return defaults;
}

const Verb& DetectVerb() {
  static const Verb verb = {
      "detect",
      "groundcal detect --images PATH... --camera CAM --target T --out D [--every N] "
      "[--start S] [--end E] [--debug-dir DIR] [--whole-image-every N] [--quiet]",
      "groundcal detect --images '/usr/share/doc/opencv-doc/examples/data/left[01]*.jpg' "
      "--camera /usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml "
      "--target tests/data/targets/opencv-left-chessboard.json --out left.json",
      {"images", "camera", "target", "out", "every", "start", "end", "debug_dir",
       "whole_image_every", "quiet"},
      &RunDetect,
      "images",
      DetectDefaults()};
  return verb;
}

}  // namespace groundcal::cli
