// The rules of a target (dataset-format.md, "Target"): Target::Check, the chessboard's expansion
// into line sets and the marking names. The reader (src/io/target_io.cc) parses and then calls
// Target::Check, so each rule is written once, here, as for datasets (dataset_check.cc).
#include <cmath>
#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "check_util.h"
#include "groundcal/enum_names.h"
#include "groundcal/error.h"
#include "groundcal/target.h"

namespace groundcal {
namespace {

using internal::CheckGroundDistance;
using internal::CheckGroundPose;
using internal::CheckMinimumCount;
using internal::FailInput;
using internal::FormatDouble;
using internal::PathIndex;
using internal::PathKey;
using internal::Quoted;

constexpr EnumName<Marking> kMarkingNames[] = {
    {Marking::kBright, "bright"}, {Marking::kDark, "dark"}, {Marking::kEdge, "edge"}};

// A painted width: finite and >= 0 (0: a thin line).
void CheckWidth(const std::string& source, const std::string& path, double width) {
  CheckGroundDistance(source, path, width);
  if (width < 0.0) FailInput(source, path, "must be >= 0, got " + FormatDouble(width));
}

void CheckLineSet(const std::string& source, const std::string& path, const TargetLineSet& set) {
  set.set.Check(source, path);
  CheckWidth(source, PathKey(path, "marking_width"), set.marking_width);
  if (set.marking == Marking::kEdge) {
    FailInput(source, PathKey(path, "marking"),
              "\"edge\" is a marking of single lines (lines[k].marking: one boundary between two "
              "surfaces), not of a whole set; a set's marking is \"bright\" or \"dark\"");
  }
  if (set.lines.empty()) return;
  const std::string lines_path = PathKey(path, "lines");
  if (set.lines.size() != set.set.offsets.size()) {
    FailInput(source, lines_path,
              "expected one entry per offset (" + std::to_string(set.set.offsets.size()) +
                  "), got " + std::to_string(set.lines.size()));
  }
  for (std::size_t k = 0; k < set.lines.size(); ++k) {
    const TargetLine& line = set.lines[k];
    const std::string line_path = PathIndex(lines_path, k);
    if (line.marking_width)
      CheckWidth(source, PathKey(line_path, "marking_width"), *line.marking_width);
    if (line.marking != Marking::kEdge) continue;
    if (line.marking_width && *line.marking_width > 0.0) {
      FailInput(source, PathKey(line_path, "marking_width"),
                "an edge is one boundary and has no width: must be 0 or absent, got " +
                    FormatDouble(*line.marking_width));
    }
    if (line.dashed && *line.dashed) {
      FailInput(source, PathKey(line_path, "dashed"), "an edge cannot be dashed");
    }
  }
}

void CheckChessboard(const std::string& source, const std::string& path,
                     const TargetChessboard& board) {
  const int sizes[2] = {board.columns, board.rows};
  for (std::size_t k = 0; k < 2; ++k) {
    if (sizes[k] < kMinChessboardCorners || sizes[k] > kMaxChessboardCorners) {
      FailInput(source, PathIndex(PathKey(path, "pattern"), k),
                "the pattern counts inner corners and must be from " +
                    std::to_string(kMinChessboardCorners) + " to " +
                    std::to_string(kMaxChessboardCorners) + ", got " + std::to_string(sizes[k]));
    }
  }
  const std::string square_path = PathKey(path, "square");
  CheckGroundDistance(source, square_path, board.square);
  if (!(board.square > 0.0)) {
    FailInput(source, square_path, "must be > 0, got " + FormatDouble(board.square));
  }
  if (board.square < kMinOffsetSeparation) {
    FailInput(source, square_path,
              "a square of " + FormatDouble(board.square) + " m is below " +
                  FormatDouble(kMinOffsetSeparation) +
                  " m, the least spacing of the lines of one set (a unit error?)");
  }
}

std::vector<double> BoardOffsets(int count, double square) {
  std::vector<double> offsets(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) offsets[k] = k == 0 ? 0.0 : -k * square;
  return offsets;
}

}  // namespace

const char* MarkingName(Marking marking) { return NameOf(kMarkingNames, marking); }

Marking ParseMarking(const std::string& name) { return ParseName(kMarkingNames, name, "marking"); }

ResolvedLine TargetLineSet::Line(std::size_t index) const {
  ResolvedLine line;
  line.marking = marking;
  line.marking_width = marking_width;
  line.dashed = dashed;
  if (index < lines.size()) {
    const TargetLine& entry = lines[index];
    if (entry.marking) line.marking = *entry.marking;
    if (entry.marking_width) line.marking_width = *entry.marking_width;
    if (entry.dashed) line.dashed = *entry.dashed;
  }
  if (line.marking == Marking::kEdge) {
    line.marking_width = 0.0;
    line.dashed = false;
  }
  return line;
}

std::vector<LineSet> ChessboardLineSets(const TargetChessboard& board) {
  LineSet rows;
  rows.name = "rows";
  rows.direction_deg = 0.0;
  rows.offsets = BoardOffsets(board.rows, board.square);
  LineSet columns;
  columns.name = "columns";
  columns.direction_deg = 90.0;
  columns.offsets = BoardOffsets(board.columns, board.square);
  return {rows, columns};
}

std::vector<LineSet> Target::DatasetLineSets() const {
  if (chessboard) return ChessboardLineSets(*chessboard);
  std::vector<LineSet> sets;
  sets.reserve(line_sets.size());
  for (const TargetLineSet& set : line_sets) sets.push_back(set.set);
  return sets;
}

void Target::Check(const std::string& source) const {
  if (chessboard) {
    if (!line_sets.empty()) {
      FailInput(source, "line_sets",
                "a target has line_sets or a chessboard, not both (the chessboard's rows and "
                "columns are its line sets)");
    }
  } else {
    CheckMinimumCount(source, "line_sets", line_sets.size(), 1);
    if (line_sets.size() > kMaxTargetLineSets) {
      FailInput(source, "line_sets",
                "at most " + std::to_string(kMaxTargetLineSets) +
                    " line sets (detection searches each in every frame), got " +
                    std::to_string(line_sets.size()));
    }
    std::map<std::string, std::size_t> set_of_name;
    for (std::size_t k = 0; k < line_sets.size(); ++k) {
      const std::string path = PathIndex("line_sets", k);
      CheckLineSet(source, path, line_sets[k]);
      const auto [it, inserted] = set_of_name.emplace(line_sets[k].set.name, k);
      if (!inserted) {
        FailInput(source, PathKey(path, "name"),
                  "line set " + Quoted(it->first) + " is also line_sets[" +
                      std::to_string(it->second) + "]: names must be unique");
      }
    }
  }
  CheckGroundDistance(source, "camera_position.x", camera_x);
  if (mount_guess) CheckGroundPose(source, "mount_guess", *mount_guess);
  if (roi) {
    CheckGroundDistance(source, "roi.near", roi->near);
    CheckGroundDistance(source, "roi.far", roi->far);
    if (!(roi->near > 0.0)) {
      FailInput(source, "roi.near", "must be > 0, got " + FormatDouble(roi->near));
    }
    if (!(roi->far > roi->near)) {
      FailInput(source, "roi.far",
                "must be beyond roi.near (" + FormatDouble(roi->near) + "), got " +
                    FormatDouble(roi->far));
    }
  }
  if (chessboard) CheckChessboard(source, "chessboard", *chessboard);
}

}  // namespace groundcal
