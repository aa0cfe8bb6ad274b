// The target: what is painted or laid on the ground, as `groundcal detect` reads it
// (dataset-format.md, "Target"; the `groundcal-target` file, version 1). A target holds the line
// sets of a dataset plus what a detector needs to find them (painted width, bright or dark
// paint, dashes, a rough mount, the ground range to search), or a chessboard lying on the ground.
#pragma once

#include <cstddef>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/dataset.h"
#include "groundcal/pose.h"

namespace groundcal {

// How a line shows in the image: paint lighter than the ground around it, tape or joints darker
// than it, or a single boundary between two surfaces (a curb, the asphalt's border), whose
// offset is the boundary itself. `edge` is a property of one line (TargetLine), never of a set.
enum class Marking { kBright, kDark, kEdge };
const char* MarkingName(Marking marking);       // "bright", "dark", "edge"
Marking ParseMarking(const std::string& name);  // throws InputError

// One entry of a set's `lines[]`: what this line overrides of its set (absent: the set's).
struct TargetLine {
  std::optional<Marking> marking;
  std::optional<double> marking_width;  // m
  std::optional<bool> dashed;
};

// What one line of a set is once its overrides are applied. An edge has no width and no dashes.
struct ResolvedLine {
  Marking marking = Marking::kBright;
  double marking_width = 0.0;  // m; 0: a thin line (one edge pair or ridge), or an edge
  bool dashed = false;
};

struct TargetLineSet {
  // name, direction_deg, offsets (the markings' centre lines) and offset_sigma, as a dataset's.
  LineSet set;
  double marking_width = 0.0;          // m, >= 0; 0: thin lines (tile joints)
  Marking marking = Marking::kBright;  // bright or dark (not edge)
  bool dashed = false;
  std::vector<TargetLine> lines;  // empty, or one entry per offset

  // Line `index` of the set (0 <= index < set.offsets.size()) with its overrides applied.
  ResolvedLine Line(std::size_t index) const;
};

// `chessboard`: a board lying on the ground, with the origin at its first inner corner, board x
// along X and board y along -Y (as FromBoardOnGround).
struct TargetChessboard {
  int columns = 0;      // inner corners per row (pattern[0])
  int rows = 0;         // inner corners per column (pattern[1])
  double square = 0.0;  // m
};

// At most this many inner corners per side of a chessboard (a board of 1000 x 1000 squares is
// far beyond any printed one; the bound keeps the expansion's memory small), and at least this
// many (OpenCV's chessboard finder refuses a side of 2).
constexpr int kMaxChessboardCorners = 1000;
constexpr int kMinChessboardCorners = 3;
// At most this many line sets in a target: detection searches each set's vanishing point in
// every frame (100 sets took 2.8 s a frame); a road, a floor's grid or a car park has one to
// three.
constexpr std::size_t kMaxTargetLineSets = 8;

// `roi`: the ground range to search, metres ahead of the camera along X.
struct GroundRoi {
  double near = 0.0;  // > 0
  double far = 0.0;   // > near
};

struct Target {
  std::vector<TargetLineSet> line_sets;   // empty when the target is a chessboard
  double camera_x = 0.0;                  // camera_position.x, m
  std::optional<GroundPose> mount_guess;  // degrees and metres
  std::optional<GroundRoi> roi;
  std::optional<TargetChessboard> chessboard;

  // The line sets as a dataset has them: those of line_sets, or the chessboard's two
  // (ChessboardLineSets).
  std::vector<LineSet> DatasetLineSets() const;

  // Every rule of dataset-format.md's "Target" section; throws InputError
  // "<source>: <json path>: <what>" as Dataset::Check does (src/core/target_check.cc):
  //   - line_sets (1 to kMaxTargetLineSets, unique names, each LineSet::Check) or a chessboard,
  //     not both;
  //   - marking_width finite and >= 0; a set's marking bright or dark; lines[] empty or one
  //     entry per offset, each width finite and >= 0; an edge line with no width (> 0) and not
  //     dashed;
  //   - a finite camera_position.x; a mount_guess with finite numbers and height > 0;
  //   - a roi with finite 0 < near < far;
  //   - a chessboard pattern of 3 to kMaxChessboardCorners inner corners per side and a finite
  //     square of at least kMinOffsetSeparation.
  void Check(const std::string& source = "<target>") const;
};

// The chessboard as two line sets (dataset-format.md): its rows the set `rows` (direction 0,
// offsets -r * square for r = 0 .. rows - 1) and its columns the set `columns` (direction 90,
// offsets -c * square for c = 0 .. columns - 1), offset_sigma 0. The first offset is 0.0, not
// -0.0.
std::vector<LineSet> ChessboardLineSets(const TargetChessboard& board);

// Readers parse strictly (JSON syntax, types, required keys, unknown keys refused unless they
// start with `x-`), within the JSON readers' limits (src/io/json_reader.h: nesting, token size,
// 2 GiB), then call Target::Check; every error is an InputError "<source>: <json path>: <what>".
// Part of the formats layer (src/io/target_io.cc).
Target ReadTarget(std::istream& in, const std::string& source = "<stream>");
Target ReadTargetFile(const std::string& path);

// Writers use full precision, so that a file read back gives the same target bit for bit. They
// write what they are given (Error on a number that is not finite); the rules are the reader's.
// Optional keys are written when they differ from their defaults; a line's overrides only
// where it has them.
void WriteTarget(const Target& target, std::ostream& out);
// Through WriteFileAtomically: the file holds the previous content or the new one whole.
void WriteTargetFile(const Target& target, const std::string& path);

}  // namespace groundcal
