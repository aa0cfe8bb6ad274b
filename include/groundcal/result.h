// Result files of `groundcal solve` and `groundcal refine` (dataset-format.md, "Result").
#pragma once

#include <cstddef>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/pose.h"

namespace groundcal {

struct FrameResult {
  std::string id;
  bool ok = false;
  std::string error;  // the reason, when !ok
  GroundPose pose;    // valid when ok
  // The closed-form pose that seeded a refinement (`pose_closed_form`), when there is one.
  std::optional<GroundPose> pose_closed_form;
  // 1 sigma of each pose number (deg, m), where the method gives it.
  std::optional<GroundPose> sigma;
  std::optional<double> rms_px;  // RMS of the point-to-line residuals, pixels
  std::optional<int> inliers;    // points that the robust loss kept, where there is one
  // What the method left out of a solved frame and why (a line set it could not use), written
  // as `warnings` when there is any.
  std::vector<std::string> warnings;

  // A non-empty id; plausible poses (as a truth: internal::CheckGroundPose); sigma, rms_px and
  // inliers >= 0; warnings only on a solved frame. Throws InputError as Result::Check.
  void Check(const std::string& source = "<result>", const std::string& path = "frame") const;
};

struct ResultSummary {
  int frames = 0;
  int ok = 0;
  int failed = 0;
  double seconds = 0.0;
};

struct Result {
  std::string dataset;  // path or name of the dataset
  std::string method;   // closed_form, refined, or an OpenCV baseline's name
  std::vector<FrameResult> frames;
  std::optional<GroundPose> mount;        // the static mount, where the method has one
  std::optional<GroundPose> mount_sigma;  // its 1 sigma; NaN for those of mount_unobservable
  // Mount numbers ("yaw", "pitch", "roll", "height", "lateral") that the data do not observe:
  // held by the gauge at their seed. Written as mount.unobservable, their sigma null (NaN).
  std::vector<std::string> mount_unobservable;
  // Shared blocks that the method refined, where it freed them: the intrinsics (fx, fy, cx, cy,
  // pixels; the dataset's where they were held) and each line set's offsets (m).
  struct Intrinsics {
    double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  };
  std::optional<Intrinsics> intrinsics;
  std::vector<std::pair<std::string, std::vector<double>>> line_offsets;
  ResultSummary summary;

  // Recounts summary.frames, .ok and .failed from the frames.
  void UpdateCounts();

  // The rules of dataset-format.md's "Result" that the file format cannot express by itself
  // (the reader parses, then calls Check): a non-empty method, frames with unique ids (each as
  // FrameResult::Check), a plausible mount whose `unobservable` names pose numbers, each once, a
  // mount sigma only with a mount, all sigma >= 0 (NaN: `unobservable`), intrinsics with fx,
  // fy > 0, line offsets of distinct, non-empty set names with >= 2 finite numbers each, summary
  // counts and seconds >= 0. Throws InputError "<source>: <JSON path>: <what>".
  void Check(const std::string& source = "<result>") const;
};

// Why `pose` is not one a result may hold, in words (the result reader's rule, a truth's:
// height > 0, |pitch| <= 90 deg, |yaw| and |roll| <= 360 deg, lengths within 10^6 m); empty when
// it may. solve and refine fail a frame whose pose may not (and refine a mount), so that every
// result they write reads back.
std::string ImplausiblePose(const GroundPose& pose);

Result ReadResult(std::istream& in, const std::string& source = "<stream>");
Result ReadResultFile(const std::string& path);
void WriteResult(const Result& result, std::ostream& out);
void WriteResultFile(const Result& result, const std::string& path);

namespace internal {
class StreamedJsonRoot;
}

// A result written frame by frame, for recordings too long to hold (groundcal solve): the text is
// WriteResult's byte for byte, and the memory one frame's.
//
//   ResultWriter writer(dataset_name, "closed_form", out);
//   for (...) writer.Add(frame_result);
//   writer.Finish(rest);  // rest: the mount, intrinsics, line offsets and summary; no frames
//
// Throws Error on a non-finite number or a failing stream; the caller discards the partial text
// (write to a temporary file: groundcal/output_file.h).
class ResultWriter {
 public:
  ResultWriter(const std::string& dataset, const std::string& method, std::ostream& out);
  ~ResultWriter();
  ResultWriter(const ResultWriter&) = delete;
  ResultWriter& operator=(const ResultWriter&) = delete;

  void Add(const FrameResult& frame);
  std::size_t frames() const { return count_; }
  // `rest.dataset` and `rest.method` are not used (the constructor's are).
  void Finish(const Result& rest);

 private:
  std::ostream& out_;
  std::unique_ptr<internal::StreamedJsonRoot> root_;
  std::size_t count_ = 0;
  bool finished_ = false;
};

}  // namespace groundcal
