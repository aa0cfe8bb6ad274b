// Reading and writing target files (dataset-format.md, "Target"): the structure here (types,
// required and unknown keys), the rules in Target::Check (src/core/target_check.cc).
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "groundcal/enum_names.h"
#include "groundcal/error.h"
#include "groundcal/target.h"
#include "json_reader.h"

namespace groundcal {
namespace {

using internal::FiniteForWriting;
using internal::Json;
using internal::JsonCursor;
using internal::JsonPathIndex;
using internal::JsonPathKey;
using internal::ObjectReader;

constexpr char kTargetFormat[] = "groundcal-target";
constexpr int kTargetVersion = 1;

constexpr Marking kMarkings[] = {Marking::kBright, Marking::kDark, Marking::kEdge};

// A marking name; fails as the other readers' enums do:
// `expected one of "bright", "dark", "edge", got string "white"`.
Marking ReadMarking(const JsonCursor& cursor) {
  const std::string value = cursor.AsString();
  std::string known;
  for (const Marking marking : kMarkings) {
    if (value == MarkingName(marking)) return marking;
    known += (known.empty() ? "\"" : ", \"") + std::string(MarkingName(marking)) + "\"";
  }
  cursor.Fail("expected one of " + known + ", got " + internal::DescribeJson(cursor.json()));
}

TargetLine ReadLine(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  TargetLine line;
  if (const auto marking = object.Optional("marking")) line.marking = ReadMarking(*marking);
  line.marking_width = object.OptionalNumber("marking_width");
  line.dashed = object.OptionalBool("dashed");
  object.Finish();
  return line;
}

TargetLineSet ReadLineSet(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  TargetLineSet set;
  set.set.name = object.Required("name").AsString();
  set.set.direction_deg = object.NumberOr("direction_deg", 0.0);
  set.set.offsets = object.Required("offsets").AsNumbers();
  set.set.offset_sigma = object.NumberOr("offset_sigma", 0.0);
  set.marking_width = object.NumberOr("marking_width", 0.0);
  if (const auto marking = object.Optional("marking")) set.marking = ReadMarking(*marking);
  set.dashed = object.OptionalBool("dashed").value_or(false);
  if (const auto lines = object.Optional("lines")) {
    for (const JsonCursor& line : lines->AsArray()) set.lines.push_back(ReadLine(line));
  }
  object.Finish();
  return set;
}

TargetChessboard ReadChessboard(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  TargetChessboard board;
  const std::vector<JsonCursor> pattern = object.Required("pattern").AsArray(2, 2);
  board.columns = pattern[0].AsInt();
  board.rows = pattern[1].AsInt();
  board.square = object.Required("square").AsNumber();
  object.Finish();
  return board;
}

// ---- writing ---------------------------------------------------------------------------------

Json NumberJson(double value, const std::string& path) {
  return Json(FiniteForWriting(value, path));
}

Json NumbersJson(const std::vector<double>& numbers, const std::string& path) {
  Json json = Json::array();
  for (std::size_t k = 0; k < numbers.size(); ++k) {
    json.push_back(FiniteForWriting(numbers[k], JsonPathIndex(path, k)));
  }
  return json;
}

Json LineSetJson(const TargetLineSet& set, const std::string& path) {
  Json json = Json::object();
  json["name"] = set.set.name;
  json["direction_deg"] = NumberJson(set.set.direction_deg, JsonPathKey(path, "direction_deg"));
  json["offsets"] = NumbersJson(set.set.offsets, JsonPathKey(path, "offsets"));
  json["offset_sigma"] = NumberJson(set.set.offset_sigma, JsonPathKey(path, "offset_sigma"));
  json["marking_width"] = NumberJson(set.marking_width, JsonPathKey(path, "marking_width"));
  json["marking"] = MarkingName(set.marking);
  json["dashed"] = set.dashed;
  if (!set.lines.empty()) {
    Json lines = Json::array();
    for (std::size_t k = 0; k < set.lines.size(); ++k) {
      const TargetLine& line = set.lines[k];
      const std::string line_path = JsonPathIndex(JsonPathKey(path, "lines"), k);
      Json entry = Json::object();
      if (line.marking) entry["marking"] = MarkingName(*line.marking);
      if (line.marking_width) {
        entry["marking_width"] =
            NumberJson(*line.marking_width, JsonPathKey(line_path, "marking_width"));
      }
      if (line.dashed) entry["dashed"] = *line.dashed;
      lines.push_back(std::move(entry));
    }
    json["lines"] = std::move(lines);
  }
  return json;
}

}  // namespace

Target ReadTarget(std::istream& in, const std::string& source) {
  Json document = internal::ParseJson(in, source);
  const internal::ScopedJsonRelease release(document);
  ObjectReader root{JsonCursor(document, source)};
  internal::ReadFormatAndVersion(root, kTargetFormat, kTargetVersion);

  Target target;
  if (!root.Has("line_sets") && !root.Has("chessboard")) {
    root.FailAt("line_sets", "missing required key (a target has line_sets or a chessboard)");
  }
  if (const auto sets = root.Optional("line_sets")) {
    for (const JsonCursor& set : sets->AsArray()) target.line_sets.push_back(ReadLineSet(set));
  }
  if (const auto position = root.Optional("camera_position")) {
    ObjectReader position_object(*position);
    target.camera_x = position_object.NumberOr("x", 0.0);
    position_object.Finish();
  }
  if (const auto guess = root.Optional("mount_guess")) {
    ObjectReader guess_object(*guess);
    // The height's rule is Target::Check's, for targets built in memory too.
    target.mount_guess = internal::ReadGroundPose(guess_object, /*positive_height=*/false);
    guess_object.Finish();
  }
  if (const auto roi = root.Optional("roi")) {
    ObjectReader roi_object(*roi);
    GroundRoi range;
    range.near = roi_object.Required("near").AsNumber();
    range.far = roi_object.Required("far").AsNumber();
    roi_object.Finish();
    target.roi = range;
  }
  if (const auto board = root.Optional("chessboard")) target.chessboard = ReadChessboard(*board);
  root.Finish();
  target.Check(source);
  return target;
}

Target ReadTargetFile(const std::string& path) {
  std::ifstream in = internal::OpenInputFile(path, "target");
  return ReadTarget(in, path);
}

void WriteTarget(const Target& target, std::ostream& out) {
  Json root = Json::object();
  root["format"] = kTargetFormat;
  root["version"] = kTargetVersion;
  if (!target.chessboard || !target.line_sets.empty()) {
    Json sets = Json::array();
    for (std::size_t k = 0; k < target.line_sets.size(); ++k) {
      sets.push_back(LineSetJson(target.line_sets[k], JsonPathIndex("line_sets", k)));
    }
    root["line_sets"] = std::move(sets);
  }
  if (target.camera_x != 0.0 || std::signbit(target.camera_x)) {
    root["camera_position"] = {{"x", NumberJson(target.camera_x, "camera_position.x")}};
  }
  if (target.mount_guess) {
    root["mount_guess"] = internal::GroundPoseToJson(*target.mount_guess, "mount_guess");
  }
  if (target.roi) {
    Json roi = Json::object();
    roi["near"] = NumberJson(target.roi->near, "roi.near");
    roi["far"] = NumberJson(target.roi->far, "roi.far");
    root["roi"] = std::move(roi);
  }
  if (target.chessboard) {
    Json board = Json::object();
    board["pattern"] = Json::array({target.chessboard->columns, target.chessboard->rows});
    board["square"] = NumberJson(target.chessboard->square, "chessboard.square");
    root["chessboard"] = std::move(board);
  }
  // Nothing reaches `out` unless the whole target can be written.
  std::ostringstream text;
  internal::WriteJson(root, text);
  out << text.str();
  out.flush();
  if (!out) throw Error("cannot write the target: the output stream failed");
}

void WriteTargetFile(const Target& target, const std::string& path) {
  std::ostringstream text;
  WriteTarget(target, text);  // throws before the file is touched
  internal::WriteTextFile(path, text.str());
}

}  // namespace groundcal
