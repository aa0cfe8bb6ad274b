// Detector: the checks, the dataset header and the choice between the chessboard and the
// markings detector.
#include <algorithm>
#include <cmath>
#include <cstdio>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <map>
#include <opencv2/core.hpp>
#include <set>
#include <string>
#include <utility>

#include "detect_internal.h"
#include "groundcal/circular.h"
#include "groundcal/closed_form.h"
#include "groundcal/detect.h"
#include "groundcal/error.h"
#include "groundcal/projection.h"

namespace groundcal {

Detector::Detector(const CameraIntrinsics& camera, const Target& target, DetectOptions options)
    : camera_(camera), target_(target), options_(options) {
  camera_.Check();
  target_.Check();
  line_sets_ = DetectionLineSets(target_);
}

Dataset Detector::DatasetHeader() const {
  Dataset dataset;
  dataset.camera = camera_;
  dataset.camera_x = target_.camera_x;
  for (const DetectionLineSet& set : line_sets_) dataset.line_sets.push_back(set.set);
  return dataset;
}

namespace {

// The frame's closed form without the target line (of a set with four or more of them in the
// frame) whose removal fits the others best, when that fit is within `max_rms_px`; `frame` then
// loses that line's observations. nullopt (and `frame` unchanged) otherwise.
std::optional<ClosedFormSolution> WithoutOneTargetLine(
    const Dataset& header, const std::vector<DetectionLineSet>& line_sets, double max_rms_px,
    Frame* frame) {
  // The target lines of each set in the frame (a marking's edges are one target line).
  std::map<std::string, std::set<std::size_t>> targets_of_set;
  const auto target_line = [&](const LineObservation& o) {
    for (const DetectionLineSet& set : line_sets)
      if (set.set.name == o.set) return set.lines[static_cast<std::size_t>(o.index)].target_line;
    return std::size_t{0};  // not reached: the detector names only its own sets
  };
  for (const LineObservation& o : frame->lines) targets_of_set[o.set].insert(target_line(o));
  std::optional<ClosedFormSolution> best;
  Frame best_frame;
  for (const auto& [set_name, targets] : targets_of_set) {
    if (targets.size() < 4) continue;   // three target lines must remain
    const std::string& set = set_name;  // a lambda cannot capture a structured binding in C++17
    for (const std::size_t dropped : targets) {
      Frame candidate = *frame;
      candidate.lines.erase(std::remove_if(candidate.lines.begin(), candidate.lines.end(),
                                           [&](const LineObservation& o) {
                                             return o.set == set && target_line(o) == dropped;
                                           }),
                            candidate.lines.end());
      try {
        ClosedFormSolution solution = SolveFrame(header, candidate);
        if (!best || solution.rms_px < best->rms_px) {
          best = std::move(solution);
          best_frame = std::move(candidate);
        }
      } catch (const Error&) {
        // This line was needed: the frame without it cannot be solved.
      }
    }
  }
  if (!best || best->rms_px > max_rms_px) return std::nullopt;
  frame->lines = std::move(best_frame.lines);
  return best;
}

}  // namespace

cv::Mat Detector::Grey(const cv::Mat& image, const std::string& id) const {
  const std::string what = "frame " + id;
  if (image.cols != camera_.width || image.rows != camera_.height) {
    throw InputError(what + ": the image is " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + ", the camera's " +
                     std::to_string(camera_.width) + "x" + std::to_string(camera_.height));
  }
  return ToGrey8(image, what);
}

FrameDetection Detector::Detect(const cv::Mat& image, const std::string& id,
                                const std::optional<GroundPose>& prior) const {
  const cv::Mat grey = Grey(image, id);
  FrameDetection detection =
      target_.chessboard ? internal::DetectChessboard(grey, *target_.chessboard, id)
                         : internal::DetectMarkings(grey, camera_, target_, line_sets_, options_,
                                                    prior ? prior : target_.mount_guess, id);
  detection.frame.id = id;
  detection.vanishing_rays.resize(line_sets_.size());
  if (target_.chessboard && !detection.frame.rejected) {
    const std::optional<GroundPose>& reference = prior ? prior : target_.mount_guess;
    if (reference) TurnChessboardTowards(reference->yaw, &detection.frame);
  }
  if (!detection.frame.rejected) SolveAndCheck(detection);
  return detection;
}

void Detector::TurnChessboardTowards(double yaw, Frame* frame) const {
  const Dataset header = DatasetHeader();
  std::optional<double> best_turn;
  for (Frame& turned : internal::ChessboardTurns(*frame, *target_.chessboard)) {
    try {
      const double turn = std::abs(WrappedDeg(SolveFrame(header, turned).pose.ToPose().yaw - yaw));
      if (!best_turn || turn < *best_turn - 1e-9) {
        best_turn = turn;
        frame->lines = std::move(turned.lines);
      }
    } catch (const Error&) {
      // Not solved in this labelling: another, or the frame as it is (SolveAndCheck says why).
    }
  }
}

FrameDetection Detector::DetectNear(const cv::Mat& image, const std::string& id,
                                    const FrameDetection& previous) const {
  if (target_.chessboard || previous.frame.rejected || !previous.closed_form)
    return Detect(image, id, previous.closed_form);
  const cv::Mat grey = Grey(image, id);
  std::optional<FrameDetection> near = internal::DetectInBands(
      grey, camera_, target_, line_sets_, options_, previous.frame, *previous.closed_form, id);
  if (near && SolveAndCheck(*near)) return std::move(*near);
  return Detect(image, id, previous.closed_form);
}

bool Detector::WithinRoi(const GroundFromCamera& pose, Frame* frame) const {
  const Eigen::Matrix3d K = camera_.K();
  bool changed = false;
  std::vector<LineObservation> kept;
  for (LineObservation& line : frame->lines) {
    const std::vector<Eigen::Vector2d> ideal = UndistortPixels(camera_, line.points);
    std::vector<Eigen::Vector2d> inside;
    for (std::size_t k = 0; k < ideal.size(); ++k) {
      const std::optional<Eigen::Vector3d> ground = BackProjectToGround(K, pose, ideal[k]);
      const double ahead = ground ? ground->x() - pose.translation.x() : -1.0;
      if (ahead >= target_.roi->near && ahead <= target_.roi->far) inside.push_back(line.points[k]);
    }
    if (inside.size() != line.points.size()) changed = true;
    if (static_cast<int>(inside.size()) < options_.min_points_per_line) continue;
    line.points = std::move(inside);
    kept.push_back(std::move(line));
  }
  frame->lines = std::move(kept);
  return changed;
}

std::optional<std::string> Detector::FarFromTheMountGuess(const GroundPose& pose) const {
  if (!target_.mount_guess) return std::nullopt;
  const GroundPose& guess = *target_.mount_guess;
  const auto turn = [](double a, double b) { return std::abs(std::remainder(a - b, 360.0)); };
  const double worst = std::max(
      {turn(pose.yaw, guess.yaw), turn(pose.pitch, guess.pitch), turn(pose.roll, guess.roll)});
  const double ratio = pose.height / guess.height;
  if (worst <= options_.max_guess_angle_deg && ratio <= options_.max_guess_height_ratio &&
      ratio >= 1.0 / options_.max_guess_height_ratio)
    return std::nullopt;
  char text[240];
  std::snprintf(text, sizeof text,
                "the lines put the camera far from the mount guess (yaw %.1f, pitch %.1f, roll "
                "%.1f deg, height %.2f m against %.1f, %.1f, %.1f, %.2f): lines that are no "
                "markings were taken for the target's",
                pose.yaw, pose.pitch, pose.roll, pose.height, guess.yaw, guess.pitch, guess.roll,
                guess.height);
  return std::string(text);
}

bool Detector::SolveAndCheck(FrameDetection& detection) const {
  // The lines must agree on one pose: a line associated with the wrong offset (or no marking
  // at all) shows as a closed form that does not fit them.
  const Dataset header = DatasetHeader();
  bool dropped = false;
  try {
    ClosedFormSolution solution = SolveFrame(header, detection.frame);
    if (solution.rms_px > options_.max_frame_rms_px) {
      // One line that is no marking (the base of an obstacle standing on the ground, a seam
      // through the vanishing point) among lines that agree: the frame without it.
      std::set<std::pair<std::string, int>> before;
      for (const LineObservation& o : detection.frame.lines) before.insert({o.set, o.index});
      std::optional<ClosedFormSolution> without =
          WithoutOneTargetLine(header, line_sets_, options_.max_frame_rms_px, &detection.frame);
      if (without) {
        solution = *without;
        dropped = true;
        // The left-out target line's segments (its edges' and centre's) are no longer
        // associated (--debug-dir).
        for (const LineObservation& o : detection.frame.lines) before.erase({o.set, o.index});
        std::set<std::pair<std::string, std::size_t>> left_out;
        for (const auto& [set, index] : before) {
          for (const DetectionLineSet& s : line_sets_)
            if (s.set.name == set) left_out.insert({set, s.lines[index].target_line});
        }
        for (DetectedSegment& segment : detection.segments) {
          if (segment.set < 0 || static_cast<std::size_t>(segment.set) >= line_sets_.size() ||
              segment.line < 0)
            continue;
          const DetectionLineSet& s = line_sets_[segment.set];
          if (static_cast<std::size_t>(segment.line) < s.lines.size() &&
              left_out.count({s.set.name, s.lines[segment.line].target_line}))
            segment.line = -1;
        }
      }
    }
    if (solution.rms_px > options_.max_frame_rms_px) {
      char text[160];
      std::snprintf(text, sizeof text,
                    "the lines do not agree on one pose (closed form RMS %.2f px, more than "
                    "%.2f): a line is associated with the wrong offset",
                    solution.rms_px, options_.max_frame_rms_px);
      detection.frame.rejected = text;
      return false;
    }
    if (std::optional<std::string> far = FarFromTheMountGuess(solution.Pose())) {
      detection.frame.rejected = *far;
      return false;
    }
    // The target's roi: the points whose ground point, as the frame's pose puts it, lies
    // outside the range ahead of the camera are left out, and the frame solved again.
    if (target_.roi && WithinRoi(solution.pose, &detection.frame)) {
      char where[96];
      std::snprintf(where, sizeof where, " (the target's roi, %.1f to %.1f m ahead)",
                    target_.roi->near, target_.roi->far);
      if (detection.frame.lines.empty()) {
        detection.frame.rejected = std::string("no line has points within the roi") + where;
        return false;
      }
      try {
        solution = SolveFrame(header, detection.frame);
      } catch (const Error& e) {
        detection.frame.rejected =
            std::string("the closed form cannot solve the lines within the roi") + where + ": " +
            e.what();
        return false;
      }
      if (solution.rms_px > options_.max_frame_rms_px) {
        char text[240];
        std::snprintf(text, sizeof text,
                      "the lines within the roi%s do not agree on one pose (closed form RMS "
                      "%.2f px, more than %.2f)",
                      where, solution.rms_px, options_.max_frame_rms_px);
        detection.frame.rejected = text;
        return false;
      }
      if (std::optional<std::string> far = FarFromTheMountGuess(solution.Pose())) {
        detection.frame.rejected = *far;
        return false;
      }
    }
    const GroundPose pose = solution.Pose();
    detection.closed_form = pose;
    detection.closed_form_rms_px = solution.rms_px;
    // The vanishing point of each set found, as the pose puts it: one fit to every line of the
    // frame (the least-squares point of a set's lines alone was 0.6 deg off in a floor grid
    // whose pose was right to 0.005 deg, and frame selection refused the frame for it).
    for (std::size_t s = 0; s < line_sets_.size(); ++s) {
      if (!detection.vanishing_rays[s]) continue;
      Eigen::Vector3d ray = solution.pose.rotation.transpose() * line_sets_[s].set.Direction();
      if (ray.z() < 0.0) ray = -ray;
      detection.vanishing_rays[s] = ray;
    }
  } catch (const Error& e) {
    detection.frame.rejected = std::string("the closed form cannot solve the lines: ") + e.what();
    return false;
  }
  return !dropped;
}

void KeepFrameBuffersAllocated() {
#if defined(__GLIBC__)
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TOP_PAD, 64 << 20);
#endif
}

SequenceDetector::SequenceDetector(const Detector& detector, int whole_image_every)
    : detector_(detector), whole_image_every_(whole_image_every) {}

FrameDetection SequenceDetector::Next(const cv::Mat& image, const std::string& id) {
  std::optional<GroundPose> prior;
  if (last_used_) prior = last_used_->closed_form;
  if (detector_.IsChessboard()) {
    // The board's origin at the corner that keeps its yaw nearest the mount guess, or else the
    // circular mean of the frames' so far (the first frame: the image's rule), so that the
    // frames' series and their median mean one corner.
    std::optional<GroundPose> reference;
    if (!detector_.target().mount_guess && !board_yaws_.empty()) {
      reference.emplace();
      reference->yaw = CircularMeanDeg(board_yaws_);
    }
    FrameDetection detection = detector_.Detect(image, id, reference);
    if (!detection.frame.rejected && detection.closed_form)
      board_yaws_.push_back(detection.closed_form->yaw);
    return detection;
  }
  FrameDetection detection = last_used_ && in_bands_ + 1 < whole_image_every_
                                 ? detector_.DetectNear(image, id, *last_used_)
                                 : detector_.Detect(image, id, prior);
  in_bands_ = detection.band_search ? in_bands_ + 1 : 0;
  // A prior that misled the search (a jump between photographs): the whole image again. (A
  // chessboard is searched for in the whole image anyway.)
  if (detection.frame.rejected && prior && !detector_.IsChessboard()) {
    detection = detector_.Detect(image, id);
  }
  if (!detection.frame.rejected && detection.closed_form) {
    last_used_ = detection;
    std::vector<DetectedSegment>().swap(last_used_->segments);
  }
  return detection;
}

}  // namespace groundcal
