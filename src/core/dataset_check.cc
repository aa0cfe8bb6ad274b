// The rules of a dataset (dataset-format.md, "Dataset"): Dataset::Check and the checks of the
// structs inside. The reader (src/io/dataset_io.cc) parses and then calls Dataset::Check, so each
// rule is written once, here, and library users who build a Dataset in memory get the same
// messages as file users.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iomanip>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "check_util.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"

namespace groundcal {
namespace {

using internal::CheckFiniteInput;
using internal::CheckGroundDistance;
using internal::CheckGroundPose;
using internal::CheckMinimumCount;
using internal::FailInput;
using internal::FormatDouble;
using internal::FormatPair;
using internal::PathIndex;
using internal::PathKey;
using internal::Quoted;

// A vanishing point is the image of a direction, not of a point on the ground: for lines that
// are nearly parallel to the image plane it lies far outside the image, and it is still a
// well-defined measurement there. It may lie up to this many pixels outside the image on any
// side (far beyond that, a double still holds it, but such a measurement carries no usable
// direction and is more likely a unit error); observed pixels may lie at most one image size
// outside (see CheckPixel).
constexpr double kVanishingPointMargin = 1e6;

// Whether `pixel` lies within `margin_i` / `margin_j` pixels of the image (false for NaN).
bool InRange(const Eigen::Vector2d& pixel, const CameraIntrinsics& camera, double margin_i,
             double margin_j) {
  return pixel.x() >= -margin_i && pixel.x() <= camera.width + margin_i && pixel.y() >= -margin_j &&
         pixel.y() <= camera.height + margin_j;
}

// Fails at `path` unless `pixel` is finite and lies within `margin_i` / `margin_j` pixels of
// the image.
void CheckInRange(const std::string& source, const std::string& path, const Eigen::Vector2d& pixel,
                  const CameraIntrinsics& camera, double margin_i, double margin_j,
                  const char* what) {
  if (!pixel.allFinite()) {
    FailInput(source, path, std::string(what) + " " + FormatPair(pixel) + " is not finite");
  }
  const double min_i = -margin_i;
  const double max_i = camera.width + margin_i;
  const double min_j = -margin_j;
  const double max_j = camera.height + margin_j;
  if (pixel.x() < min_i || pixel.x() > max_i || pixel.y() < min_j || pixel.y() > max_j) {
    FailInput(source, path,
              std::string(what) + " " + FormatPair(pixel) + " is too far outside the " +
                  std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                  " image (allowed: i in [" + FormatDouble(min_i) + ", " + FormatDouble(max_i) +
                  "], j in [" + FormatDouble(min_j) + ", " + FormatDouble(max_j) + "])");
  }
}

// A raw pixel: a detector may extrapolate outside the image, but by no more than one image size.
void CheckPixel(const std::string& source, const std::string& path, const Eigen::Vector2d& pixel,
                const CameraIntrinsics& camera) {
  CheckInRange(source, path, pixel, camera, camera.width, camera.height, "pixel");
}

// The pixels of one line or view, `parent[k]` (the path built only for a failing pixel).
void CheckPixels(const std::string& source, const std::string& parent,
                 const std::vector<Eigen::Vector2d>& pixels, const CameraIntrinsics& camera) {
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    if (!InRange(pixels[k], camera, camera.width, camera.height)) {
      CheckPixel(source, PathIndex(parent, k), pixels[k], camera);
    }
  }
}

// A point on the ground, [x, y] m.
void CheckGroundPair(const std::string& source, const std::string& path,
                     const Eigen::Vector2d& pair) {
  CheckGroundDistance(source, PathIndex(path, 0), pair.x());
  CheckGroundDistance(source, PathIndex(path, 1), pair.y());
}

// The line set that `name` names, or a failure at `path` listing the dataset's sets.
const LineSet& FindSet(const std::string& source, const std::string& path, const std::string& name,
                       const Dataset& dataset) {
  const LineSet* set = dataset.FindLineSet(name);
  if (set == nullptr) {
    // At most kListedSets names: a message stays short for a dataset of very many sets.
    constexpr std::size_t kListedSets = 10;
    std::string names;
    for (std::size_t k = 0; k < dataset.line_sets.size() && k < kListedSets; ++k) {
      names += (names.empty() ? "" : ", ") + Quoted(dataset.line_sets[k].name);
    }
    if (dataset.line_sets.size() > kListedSets) {
      names += " and " + std::to_string(dataset.line_sets.size() - kListedSets) + " more";
    }
    FailInput(source, path,
              "unknown line set " + Quoted(name) + " (the dataset's line sets: " + names + ")");
  }
  return *set;
}

// A difference of two numbers that the message gives in full: 4 significant digits.
std::string Rounded(double value) {
  std::ostringstream out;
  out << std::setprecision(4) << value;
  return out.str();
}

// Offsets closer than kMinOffsetSeparation, in n log n: after sorting, some neighbouring pair is
// as close as the closest pair. Of the close neighbouring pairs the one whose later offset (in
// the set's order) comes first is reported, at that later offset.
void CheckOffsetSeparation(const std::string& source, const std::string& path,
                           const std::vector<double>& offsets) {
  std::vector<std::size_t> order(offsets.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&offsets](std::size_t a, std::size_t b) { return offsets[a] < offsets[b]; });
  std::size_t later = offsets.size(), earlier = 0;
  for (std::size_t k = 0; k + 1 < order.size(); ++k) {
    if (!(offsets[order[k + 1]] - offsets[order[k]] < kMinOffsetSeparation)) continue;
    const auto [lo, hi] = std::minmax(order[k], order[k + 1]);
    if (hi < later || (hi == later && lo < earlier)) {
      later = hi;
      earlier = lo;
    }
  }
  if (later == offsets.size()) return;
  const double a = offsets[later], b = offsets[earlier];
  const std::string where = PathIndex(PathKey(path, "offsets"), later);
  if (a == b) {
    FailInput(source, where,
              "offset " + FormatDouble(a) + " is also offsets[" + std::to_string(earlier) +
                  "]: the offsets must be distinct");
  }
  FailInput(source, where,
            "offset " + FormatDouble(a) + " is " + Rounded(std::abs(a - b)) + " m from offsets[" +
                std::to_string(earlier) + "] (" + FormatDouble(b) +
                "): offsets of one set must be at least " + FormatDouble(kMinOffsetSeparation) +
                " m apart (closer lines are one line seen twice)");
}

}  // namespace

void LineSet::Check(const std::string& source, const std::string& path) const {
  if (name.empty()) FailInput(source, PathKey(path, "name"), "must not be empty");
  CheckFiniteInput(source, PathKey(path, "direction_deg"), direction_deg);
  const std::string offsets_path = PathKey(path, "offsets");
  CheckMinimumCount(source, offsets_path, offsets.size(), 2);
  for (std::size_t k = 0; k < offsets.size(); ++k) {
    if (!(std::abs(offsets[k]) <= kMaxGroundDistance))
      CheckGroundDistance(source, PathIndex(offsets_path, k), offsets[k]);
  }
  CheckOffsetSeparation(source, path, offsets);
  CheckFiniteInput(source, PathKey(path, "offset_sigma"), offset_sigma);
  if (offset_sigma < 0.0) {
    FailInput(source, PathKey(path, "offset_sigma"),
              "must be >= 0, got " + FormatDouble(offset_sigma));
  }
  std::vector<int> seen(offsets.size(), -1);
  for (std::size_t g = 0; g < offset_groups.size(); ++g) {
    const std::string group_path = PathIndex(PathKey(path, "offset_groups"), g);
    CheckMinimumCount(source, group_path, offset_groups[g].size(), 2);
    for (std::size_t k = 0; k < offset_groups[g].size(); ++k) {
      const int line = offset_groups[g][k];
      if (line < 0 || line >= static_cast<int>(offsets.size())) {
        FailInput(source, PathIndex(group_path, k),
                  "line " + std::to_string(line) + " is not a line of the set (0.." +
                      std::to_string(offsets.size() - 1) + ")");
      }
      if (seen[line] >= 0) {
        FailInput(source, PathIndex(group_path, k),
                  "line " + std::to_string(line) + " is also in offset_groups[" +
                      std::to_string(seen[line]) + "]: a line is in one group at most");
      }
      seen[line] = static_cast<int>(g);
    }
  }
}

std::vector<int> LineSet::GroupOfLines() const {
  std::vector<int> group(offsets.size(), -1);
  int next = 0;
  for (const std::vector<int>& lines : offset_groups) {
    for (int line : lines) group.at(line) = next;
    ++next;
  }
  for (int& g : group) {
    if (g < 0) g = next++;
  }
  return group;
}

int LineSet::GroupCount() const {
  const std::vector<int> group = GroupOfLines();
  return group.empty() ? 0 : *std::max_element(group.begin(), group.end()) + 1;
}

void Frame::Check(const Dataset& dataset, const std::string& source,
                  const std::string& path) const {
  const CameraIntrinsics& camera = dataset.camera;
  if (id.empty()) FailInput(source, PathKey(path, "id"), "must not be empty");
  if (time) CheckFiniteInput(source, PathKey(path, "time"), *time);
  if (image && image->empty()) FailInput(source, PathKey(path, "image"), "must not be empty");
  if (rejected && rejected->empty()) {
    FailInput(source, PathKey(path, "rejected"), "must not be empty");
  }

  // Vanishing points first: they decide how many points a line needs.
  std::map<std::string, std::size_t> vanishing_point_of_set;
  const std::string vanishing_path = PathKey(path, "vanishing_points");
  for (std::size_t k = 0; k < vanishing_points.size(); ++k) {
    const VanishingPointObservation& vp = vanishing_points[k];
    const std::string vp_path = PathIndex(vanishing_path, k);
    FindSet(source, PathKey(vp_path, "set"), vp.set, dataset);
    CheckInRange(source, PathKey(vp_path, "point"), vp.point, camera, kVanishingPointMargin,
                 kVanishingPointMargin, "vanishing point");
    const auto [it, inserted] = vanishing_point_of_set.emplace(vp.set, k);
    if (!inserted) {
      FailInput(source, vp_path,
                "line set " + Quoted(vp.set) + " already has a vanishing point in this frame (" +
                    PathIndex("vanishing_points", it->second) + ")");
    }
  }

  std::map<std::pair<std::string, int>, std::size_t> line_of;
  const std::string lines_path = PathKey(path, "lines");
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const LineObservation& line = lines[k];
    const std::string line_path = PathIndex(lines_path, k);
    const LineSet& set = FindSet(source, PathKey(line_path, "set"), line.set, dataset);
    if (line.index < 0 || static_cast<std::size_t>(line.index) >= set.offsets.size()) {
      FailInput(source, PathKey(line_path, "index"),
                "index " + std::to_string(line.index) + " is out of range: line set " +
                    Quoted(set.name) + " has " + std::to_string(set.offsets.size()) +
                    " offsets (indices 0 to " + std::to_string(set.offsets.size() - 1) + ")");
    }
    const auto [it, inserted] = line_of.emplace(std::make_pair(line.set, line.index), k);
    if (!inserted) {
      FailInput(source, line_path,
                "line " + std::to_string(line.index) + " of set " + Quoted(line.set) +
                    " is observed twice in this frame (also " + PathIndex("lines", it->second) +
                    ")");
    }
    const std::string points_path = PathKey(line_path, "points");
    CheckMinimumCount(source, points_path, line.points.size(), 1);
    CheckPixels(source, points_path, line.points, camera);
    if (line.points.size() < 2 && vanishing_point_of_set.count(line.set) == 0) {
      FailInput(source, points_path,
                "a line needs at least 2 points, or 1 point and a vanishing point of its set " +
                    Quoted(line.set) + " in the same frame; got 1 point and no vanishing point");
    }
  }

  if (lateral) CheckGroundDistance(source, PathKey(path, "lateral"), *lateral);
  const std::string ground_path = PathKey(path, "ground_points");
  for (std::size_t k = 0; k < ground_points.size(); ++k) {
    const std::string point_path = PathIndex(ground_path, k);
    CheckGroundPair(source, PathKey(point_path, "ground"), ground_points[k].ground);
    CheckPixel(source, PathKey(point_path, "pixel"), ground_points[k].pixel, camera);
  }
  if (truth) CheckGroundPose(source, PathKey(path, "truth"), *truth);
}

void Checkerboard::Check(const CameraIntrinsics& camera, const std::string& source,
                         const std::string& path) const {
  const int sizes[2] = {columns, rows};
  for (std::size_t k = 0; k < 2; ++k) {
    if (sizes[k] < 2) {
      FailInput(source, PathIndex(PathKey(path, "pattern"), k),
                "the pattern counts inner corners and must be at least 2, got " +
                    std::to_string(sizes[k]));
    }
  }
  CheckGroundDistance(source, PathKey(path, "square"), square);
  if (!(square > 0.0)) {
    FailInput(source, PathKey(path, "square"), "must be > 0, got " + FormatDouble(square));
  }
  const std::string views_path = PathKey(path, "views");
  CheckMinimumCount(source, views_path, views.size(), 1);
  const std::size_t corners_per_view =
      static_cast<std::size_t>(columns) * static_cast<std::size_t>(rows);
  for (std::size_t v = 0; v < views.size(); ++v) {
    const std::string corners_path = PathKey(PathIndex(views_path, v), "corners");
    if (views[v].size() != corners_per_view) {
      FailInput(source, corners_path,
                "expected " + std::to_string(corners_per_view) + " corners (pattern " +
                    std::to_string(columns) + " x " + std::to_string(rows) + "), got " +
                    std::to_string(views[v].size()));
    }
    CheckPixels(source, corners_path, views[v], camera);
  }
  if (reference_view < 0 || static_cast<std::size_t>(reference_view) >= views.size()) {
    FailInput(
        source, PathKey(path, "reference_view"),
        "view " + std::to_string(reference_view) + " does not exist: there " +
            (views.size() == 1 ? "is 1 view" : "are " + std::to_string(views.size()) + " views") +
            " (0 to " + std::to_string(views.size() - 1) + ")");
  }
  CheckGroundPair(source, PathKey(path, "board_origin_on_ground"), board_origin_on_ground);
}

void Dataset::CheckHeader(const std::string& source) const {
  camera.Check(source, "camera");
  CheckGroundDistance(source, "camera_position.x", camera_x);

  CheckMinimumCount(source, "line_sets", line_sets.size(), 1);
  std::map<std::string, std::size_t> set_of_name;
  for (std::size_t k = 0; k < line_sets.size(); ++k) {
    const std::string path = PathIndex("line_sets", k);
    line_sets[k].Check(source, path);
    const auto [it, inserted] = set_of_name.emplace(line_sets[k].name, k);
    if (!inserted) {
      FailInput(source, PathKey(path, "name"),
                "line set " + Quoted(it->first) + " is also line_sets[" +
                    std::to_string(it->second) + "]: names must be unique");
    }
  }
}

FrameSequenceCheck::FrameSequenceCheck(const Dataset& dataset, std::string source, bool keep_ids)
    : dataset_(dataset), source_(std::move(source)), keep_ids_(keep_ids) {}

void FrameSequenceCheck::FailRepeatedId(const std::string& source, std::size_t index,
                                        const std::string& id, std::size_t first) {
  FailInput(source, PathKey(PathIndex("frames", index), "id"),
            "frame id " + Quoted(id) + " is also frames[" + std::to_string(first) +
                "]: ids must be unique");
}

void FrameSequenceCheck::Add(const Frame& frame) {
  // A refused frame leaves the check as it was: the next one is checked as frames[k] again.
  const std::size_t k = count_;
  const std::string path = PathIndex("frames", k);
  frame.Check(dataset_, source_, path);
  if (const auto it = frame_of_id_.find(frame.id); it != frame_of_id_.end()) {
    FailRepeatedId(source_, k, frame.id, it->second);
  }
  if (frame.time && last_time_ && *frame.time < *last_time_) {
    FailInput(source_, PathKey(path, "time"),
              "time " + FormatDouble(*frame.time) + " is before frames[" +
                  std::to_string(last_timed_) + "].time " + FormatDouble(*last_time_) +
                  ": times must not decrease");
  }
  if (keep_ids_) frame_of_id_.emplace(frame.id, k);
  if (frame.time) {
    last_time_ = frame.time;
    last_timed_ = k;
  }
  ++count_;
}

void FrameSequenceCheck::Finish() const { CheckMinimumCount(source_, "frames", count_, 1); }

void Dataset::Check(const std::string& source) const {
  CheckHeader(source);
  CheckMinimumCount(source, "frames", frames.size(), 1);
  FrameSequenceCheck sequence(*this, source);
  for (const Frame& frame : frames) sequence.Add(frame);
  if (checkerboard) checkerboard->Check(camera, source, "checkerboard");
}

}  // namespace groundcal
