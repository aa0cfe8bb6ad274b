// The dataset: camera, line sets, frames of observations (dataset-format.md).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/pose.h"

namespace groundcal {

struct Dataset;

// Two offsets of one line set closer than this (m) are refused by LineSet::Check. The closed form
// tells lines apart by their image lines, and a pair's part in it is the ratio of its image
// separation to its offset difference: 1 mm seen 2.5 m away through a 1000 px lens is 0.4 px,
// below a line detector's noise, so the pair is one line seen twice (or a typo, millimetres for
// metres) and the roll and height it gives are noise. No painted marking, tape or tile joint lies
// within 1 mm of the next; the closed form itself needs 1e-9 m (and min_offset_span overall).
constexpr double kMinOffsetSeparation = 0.001;
// Every length on the ground that an input gives (offsets, camera_position.x, a frame's lateral,
// ground points, a truth's height, lateral and x, a checkerboard's square and origin) lies within
// this many metres of the origin: 1000 km, beyond any robot's site. A larger number is a unit or
// typing error, and near the double's limit (1e308) the solvers' sums overflow to infinity.
constexpr double kMaxGroundDistance = 1e6;

// The checks below throw InputError with the readers' message, "<source>: <path>: <what>", where
// <path> is the JSON path of the problem in a dataset file (`frames[3].lines[1].index`) and
// <source> names the input (a file name; "<dataset>" by default). They hold every rule of
// dataset-format.md that the file format cannot express by itself (the reader parses, then calls
// Dataset::Check), plus the rules a file cannot break (finite numbers). Each checks its own
// fields under `path`.

// A family of parallel ground lines: direction u = (cos a, sin a, 0), offsets along
// w = (-sin a, cos a, 0). For a = 0 the offsets are the lines' Y.
struct LineSet {
  std::string name;             // unique within the dataset
  double direction_deg = 0.0;   // a, from X towards Y
  std::vector<double> offsets;  // signed, distinct, >= 2
  double offset_sigma = 0.0;    // 1 sigma of the measured offsets, m (0: exact)
  // Lines whose offsets are uncertain together, by index: the two edges (and centre line) of one
  // painted marking, which is off by offset_sigma as a whole while its width is exact. A line in
  // no group is uncertain on its own.
  std::vector<std::vector<int>> offset_groups;

  Eigen::Vector3d Direction() const;  // u
  Eigen::Vector3d Normal() const;     // w
  // The group of every line: the listed groups in order, then each ungrouped line on its own.
  std::vector<int> GroupOfLines() const;
  int GroupCount() const;

  // A non-empty name, a finite direction, >= 2 offsets within kMaxGroundDistance, at least
  // kMinOffsetSeparation apart (the message names both), a finite offset_sigma >= 0, groups of
  // >= 2 lines of the set, each line in one group at most.
  void Check(const std::string& source = "<dataset>", const std::string& path = "line_set") const;
};

// Raw pixels observed on one line of a set.
struct LineObservation {
  std::string set;
  int index = 0;                        // which offset of the set
  std::vector<Eigen::Vector2d> points;  // raw (distorted) pixels, in the order given
};

struct VanishingPointObservation {
  std::string set;
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  // raw pixel
};

// A marker with a known ground position and its raw pixel.
struct GroundPointObservation {
  Eigen::Vector2d ground = Eigen::Vector2d::Zero();  // (X, Y) in G, m
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();   // raw pixel
};

struct Frame {
  std::string id;
  std::optional<double> time;  // s, non-decreasing over the frames
  std::vector<LineObservation> lines;
  std::vector<VanishingPointObservation> vanishing_points;
  std::optional<double> lateral;  // known lateral position b in this frame, m
  std::vector<GroundPointObservation> ground_points;
  std::optional<GroundPose> truth;
  // Frames detected from images (dataset-format.md, "Frames detected from images"): the image's
  // path relative to the dataset file (or a video's `path#frame`), and why frame selection left
  // the frame out. A frame with an image may have no lines (the file then omits `lines`).
  std::optional<std::string> image;
  std::optional<std::string> rejected;

  // The frame's rules within `dataset` (its line sets and camera): a non-empty id; finite
  // numbers; every line and vanishing point naming a set of the dataset, lines by an index
  // within it, each line once, with >= 1 point (>= 2 unless the frame has the set's vanishing
  // point), at most one vanishing point per set; pixels at most one image size outside the image
  // (vanishing points 1e6 px); a truth with height > 0; an `image` and a `rejected` that are not
  // empty when present. Not the rules between frames (unique ids,
  // times), which Dataset::Check holds.
  void Check(const Dataset& dataset, const std::string& source = "<dataset>",
             const std::string& path = "frame") const;
};

// Views of a checkerboard lying on the ground, for the OpenCV static-calibration baseline.
struct Checkerboard {
  int columns = 0;      // inner corners per row
  int rows = 0;         // inner corners per column
  double square = 0.0;  // m
  int reference_view = 0;
  Eigen::Vector2d board_origin_on_ground = Eigen::Vector2d::Zero();
  std::vector<std::vector<Eigen::Vector2d>> views;  // raw corners, OpenCV's row-major order

  // A pattern of >= 2 x 2 inner corners, a finite square > 0, >= 1 view of exactly
  // columns x rows corners, each a pixel of `camera` (at most one image size outside), an
  // existing reference view and a finite board origin.
  void Check(const CameraIntrinsics& camera, const std::string& source = "<dataset>",
             const std::string& path = "checkerboard") const;
};

struct Dataset {
  CameraIntrinsics camera;
  double camera_x = 0.0;  // camera_position.x: the longitudinal position l, m
  std::vector<LineSet> line_sets;
  std::vector<Frame> frames;
  std::optional<Checkerboard> checkerboard;

  // The set with that name, or nullptr.
  const LineSet* FindLineSet(const std::string& name) const;

  // Every rule of dataset-format.md, in the order of a file: the camera
  // (CameraIntrinsics::Check, with its plausibility limits), a finite camera_position.x, >= 1
  // line set with unique names, >= 1 frame with unique ids and non-decreasing times (over the
  // frames that have one), the checkerboard. SolveDataset, Refine and the OpenCV baselines call
  // it on what they are given; so does the reader. Linear in the size of the dataset (the
  // camera's distortion check costs ~1 ms).
  void Check(const std::string& source = "<dataset>") const;
  // Dataset::Check's rules before the frames: the camera, camera_position.x, the line sets.
  void CheckHeader(const std::string& source = "<dataset>") const;
};

// The rules of frames given one at a time, as a writer of a long drive gives them
// (DatasetWriter): Frame::Check within `dataset` (whose own frames are not looked at), unique
// ids and non-decreasing times. Dataset::Check uses it. Keeps the ids seen, nothing else.
class FrameSequenceCheck {
 public:
  // `dataset` must outlive the check. With `keep_ids` false the ids are neither kept nor
  // checked (a reader of a long file that checks them in fixed memory; FailRepeatedId).
  FrameSequenceCheck(const Dataset& dataset, std::string source = "<dataset>",
                     bool keep_ids = true);
  // Checks the next frame, `frames[N]` in messages. A frame refused is not counted: the next
  // one is checked in its place.
  void Add(const Frame& frame);
  std::size_t frames() const { return count_; }
  // Fails unless at least one frame was added.
  void Finish() const;
  // The error of frames[index], whose id is that of frames[first] (InputError at its `id`).
  [[noreturn]] static void FailRepeatedId(const std::string& source, std::size_t index,
                                          const std::string& id, std::size_t first);

 private:
  const Dataset& dataset_;
  std::string source_;
  std::size_t count_ = 0;
  bool keep_ids_ = true;
  std::map<std::string, std::size_t> frame_of_id_;
  std::optional<double> last_time_;  // of frames[last_timed_], the last frame with a time
  std::size_t last_timed_ = 0;
};

// The frames that solve and refine use: a frame with `rejected` (a detector's refused frame,
// kept in the file for a person to see) is left out, and is not in their result. Returns
// `dataset` itself when no frame is rejected (no copy), else a copy without those frames in
// `*storage`. `rejected`, when given, receives their number.
const Dataset& WithoutRejectedFrames(const Dataset& dataset, Dataset* storage,
                                     std::size_t* rejected = nullptr);

// Readers parse (JSON syntax, types, required and unknown keys), then call Dataset::Check, and
// throw InputError with the JSON path of the first problem (`frames[3].lines[1].points[7]:
// ...`). `source` names the input in messages.
Dataset ReadDataset(std::istream& in, const std::string& source = "<stream>");
Dataset ReadDatasetFile(const std::string& path);
// A dataset file as the header of frames given one at a time (groundcal track --stdin): its
// `frames` may be missing or empty; the header's rules hold (Dataset::CheckHeader), and those of
// its frames when it has some.
Dataset ReadDatasetHeaderFile(const std::string& path);
// One frame object of a dataset file (a line of JSON Lines), parsed and typed as the reader
// parses a frame; its rules within a dataset are Frame::Check's (the caller's). Throws
// InputError "<source>: <path>: <what>".
Frame ReadFrameJson(const std::string& text, const std::string& source);

// A dataset file read frame by frame, for recordings too long to hold (groundcal solve and
// track): `start` is given the header (camera, camera_position, line sets; the checkerboard where
// the file gives it before the frames) once its rules hold, then `each` every frame in the file's
// order once its rules hold (Frame::Check within the header, unique ids, times that do not
// decrease). The memory is one frame's, not the recording's. The file's problems are
// ReadDatasetFile's, with its messages and in its order, thrown once the file is read: a frame
// that breaks a rule and the frames after it never reach `each`, but earlier ones did (and, for a
// repeated id, the frames after its first use), so the caller discards what it made of them
// (output to a temporary file: output_file.h). Ids are compared in fixed memory (a filter of
// 8 MiB) and a repeat it suspects is confirmed by reading the file's ids again; a path that is not
// a regular file (a pipe) keeps its ids instead. A file whose frames come before its camera or
// line sets is read whole first, as ReadDatasetFile reads it. Returns the header (no frames).
Dataset ReadDatasetFileFrames(const std::string& path,
                              const std::function<void(const Dataset& header)>& start,
                              const std::function<void(const Frame& frame)>& each);

// Writers use full precision, so that a file read back gives the same numbers bit for bit.
void WriteDataset(const Dataset& dataset, std::ostream& out);
void WriteDatasetFile(const Dataset& dataset, const std::string& path);

// A dataset written frame by frame, for drives too long to hold in memory (groundcal simulate):
// the text is WriteDataset's byte for byte (WriteDataset is this writer), and the memory does not
// grow with the number of frames beyond their ids.
//
//   DatasetWriter writer(header, out);  // header: camera, line sets, checkerboard; no frames
//   for (...) writer.Add(frame);        // each frame checked (FrameSequenceCheck), then written
//   writer.Finish();                    // the checkerboard and the closing brace
//
// The header is checked first (Dataset::CheckHeader, the checkerboard) and every frame before it
// is written, so that what is written reads back; a failure throws InputError naming the place
// (`<source>: frames[7].truth.height: ...`), and the caller discards the partial text (write to
// a temporary file: groundcal/output_file.h).
class DatasetWriter {
 public:
  // With `check` false the rules are not checked (WriteDataset writes any dataset whose numbers
  // are finite).
  DatasetWriter(const Dataset& header, std::ostream& out, const std::string& source = "<dataset>",
                bool check = true);
  ~DatasetWriter();
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  // Throws InputError for a frame that breaks the rules; it is not written, and the writer goes
  // on as before it (the caller decides whether to go on).
  void Add(const Frame& frame);
  std::size_t frames() const;
  // Throws InputError when no frame was added (a dataset has >= 1), Error on a failing stream.
  void Finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace groundcal
