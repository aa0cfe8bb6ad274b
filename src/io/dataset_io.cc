// Reading and writing dataset files (dataset-format.md, "Dataset").
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "json_reader.h"

namespace groundcal {
namespace {

using internal::FiniteForWriting;
using internal::FormatNumber;
using internal::Json;
using internal::JsonCursor;
using internal::JsonPathIndex;
using internal::JsonPathKey;
using internal::ObjectReader;

constexpr char kDatasetFormat[] = "groundcal-dataset";
constexpr int kDatasetVersion = 1;

// A vanishing point is the image of a direction, not of a point on the ground: for lines that
// are nearly parallel to the image plane it lies far outside the image, and it is still a
// well-defined measurement there. It may lie up to this many pixels outside the image on any
// side (far beyond that, a double still holds it, but such a measurement carries no usable
// direction and is more likely a unit error); observed pixels may lie at most one image size
// outside (see CheckPixel).
constexpr double kVanishingPointMargin = 1e6;

std::string Quoted(const std::string& text) { return Json(text).dump(); }

std::string FormatPixel(const Eigen::Vector2d& p) {
  return "[" + FormatNumber(p.x()) + ", " + FormatNumber(p.y()) + "]";
}

// An [x, y] pair of numbers.
Eigen::Vector2d ReadPair(const JsonCursor& cursor) {
  const std::vector<double> numbers = cursor.AsNumbers(2, 2);
  return {numbers[0], numbers[1]};
}

// Fails unless `pixel` lies within `margin_i` / `margin_j` pixels of the image.
void CheckInRange(const JsonCursor& cursor, const Eigen::Vector2d& pixel,
                  const CameraIntrinsics& camera, double margin_i, double margin_j,
                  const std::string& what) {
  const double min_i = -margin_i;
  const double max_i = camera.width + margin_i;
  const double min_j = -margin_j;
  const double max_j = camera.height + margin_j;
  if (pixel.x() < min_i || pixel.x() > max_i || pixel.y() < min_j || pixel.y() > max_j) {
    cursor.Fail(what + " " + FormatPixel(pixel) + " is too far outside the " +
                std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                " image (allowed: i in [" + FormatNumber(min_i) + ", " + FormatNumber(max_i) +
                "], j in [" + FormatNumber(min_j) + ", " + FormatNumber(max_j) + "])");
  }
}

// A raw pixel: a detector may extrapolate outside the image, but by no more than one image size.
Eigen::Vector2d ReadPixel(const JsonCursor& cursor, const CameraIntrinsics& camera) {
  const Eigen::Vector2d pixel = ReadPair(cursor);
  CheckInRange(cursor, pixel, camera, camera.width, camera.height, "pixel");
  return pixel;
}

int ReadPositiveInt(const JsonCursor& cursor) {
  const int value = cursor.AsInt();
  if (value <= 0) cursor.Fail("must be a positive integer, got " + std::to_string(value));
  return value;
}

CameraIntrinsics ReadCamera(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  CameraIntrinsics camera;
  camera.width = ReadPositiveInt(object.Required("width"));
  camera.height = ReadPositiveInt(object.Required("height"));
  camera.fx = object.Required("fx").AsPositiveNumber();
  camera.fy = object.Required("fy").AsPositiveNumber();
  camera.cx = object.Required("cx").AsNumber();
  camera.cy = object.Required("cy").AsNumber();
  if (const auto distortion = object.Optional("distortion")) {
    camera.distortion = distortion->AsNumbers();
    const std::size_t n = camera.distortion.size();
    if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
      distortion->Fail("expected 0, 4, 5, 8, 12 or 14 coefficients in OpenCV's order, got " +
                       std::to_string(n));
    }
  }
  object.Finish();
  return camera;
}

LineSet ReadLineSet(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  LineSet set;
  set.name = object.Required("name").AsNonEmptyString();
  set.direction_deg = object.NumberOr("direction_deg", 0.0);
  const std::vector<JsonCursor> offsets = object.Required("offsets").AsArray(2);
  for (std::size_t k = 0; k < offsets.size(); ++k) {
    const double offset = offsets[k].AsNumber();
    for (std::size_t earlier = 0; earlier < k; ++earlier) {
      if (set.offsets[earlier] == offset) {
        offsets[k].Fail("offset " + FormatNumber(offset) + " is also offsets[" +
                        std::to_string(earlier) + "]: the offsets must be distinct");
      }
    }
    set.offsets.push_back(offset);
  }
  if (const auto sigma = object.Optional("offset_sigma")) {
    set.offset_sigma = sigma->AsNonNegativeNumber();
  }
  object.Finish();
  return set;
}

// The line set that `cursor` (a string) names.
const LineSet& ReadSetName(const JsonCursor& cursor, const Dataset& dataset) {
  const std::string name = cursor.AsString();
  const LineSet* set = dataset.FindLineSet(name);
  if (set == nullptr) {
    std::string names;
    for (const LineSet& s : dataset.line_sets)
      names += (names.empty() ? "" : ", ") + Quoted(s.name);
    cursor.Fail("unknown line set " + Quoted(name) + " (the dataset's line sets: " + names + ")");
  }
  return *set;
}

VanishingPointObservation ReadVanishingPoint(const JsonCursor& cursor, const Dataset& dataset) {
  ObjectReader object(cursor);
  VanishingPointObservation observation;
  observation.set = ReadSetName(object.Required("set"), dataset).name;
  const JsonCursor point = object.Required("point");
  observation.point = ReadPair(point);
  CheckInRange(point, observation.point, dataset.camera, kVanishingPointMargin,
               kVanishingPointMargin, "vanishing point");
  object.Finish();
  return observation;
}

GroundPointObservation ReadGroundPoint(const JsonCursor& cursor, const CameraIntrinsics& camera) {
  ObjectReader object(cursor);
  GroundPointObservation observation;
  observation.ground = ReadPair(object.Required("ground"));
  observation.pixel = ReadPixel(object.Required("pixel"), camera);
  object.Finish();
  return observation;
}

Frame ReadFrame(const JsonCursor& cursor, const Dataset& dataset) {
  ObjectReader object(cursor);
  Frame frame;
  frame.id = object.Required("id").AsNonEmptyString();
  frame.time = object.OptionalNumber("time");

  // Vanishing points first: they decide how many points a line needs.
  std::map<std::string, std::size_t> vanishing_point_of_set;
  if (const auto points = object.Optional("vanishing_points")) {
    const std::vector<JsonCursor> elements = points->AsArray();
    for (std::size_t k = 0; k < elements.size(); ++k) {
      frame.vanishing_points.push_back(ReadVanishingPoint(elements[k], dataset));
      const std::string& set = frame.vanishing_points.back().set;
      const auto [it, inserted] = vanishing_point_of_set.emplace(set, k);
      if (!inserted) {
        elements[k].Fail("line set " + Quoted(set) +
                         " already has a vanishing point in this frame (" +
                         JsonPathIndex("vanishing_points", it->second) + ")");
      }
    }
  }

  std::map<std::pair<std::string, int>, std::size_t> line_of;
  const std::vector<JsonCursor> lines = object.Required("lines").AsArray();
  for (std::size_t k = 0; k < lines.size(); ++k) {
    ObjectReader line_object(lines[k]);
    LineObservation line;
    const LineSet& set = ReadSetName(line_object.Required("set"), dataset);
    line.set = set.name;
    const JsonCursor index = line_object.Required("index");
    line.index = index.AsInt();
    if (line.index < 0 || static_cast<std::size_t>(line.index) >= set.offsets.size()) {
      index.Fail("index " + std::to_string(line.index) + " is out of range: line set " +
                 Quoted(set.name) + " has " + std::to_string(set.offsets.size()) +
                 " offsets (indices 0 to " + std::to_string(set.offsets.size() - 1) + ")");
    }
    const auto [it, inserted] = line_of.emplace(std::make_pair(line.set, line.index), k);
    if (!inserted) {
      lines[k].Fail("line " + std::to_string(line.index) + " of set " + Quoted(line.set) +
                    " is observed twice in this frame (also " + JsonPathIndex("lines", it->second) +
                    ")");
    }
    const JsonCursor points = line_object.Required("points");
    for (const JsonCursor& point : points.AsArray(1)) {
      line.points.push_back(ReadPixel(point, dataset.camera));
    }
    if (line.points.size() < 2 && vanishing_point_of_set.count(line.set) == 0) {
      points.Fail("a line needs at least 2 points, or 1 point and a vanishing point of its set " +
                  Quoted(line.set) + " in the same frame; got 1 point and no vanishing point");
    }
    line_object.Finish();
    frame.lines.push_back(std::move(line));
  }

  frame.lateral = object.OptionalNumber("lateral");
  if (const auto points = object.Optional("ground_points")) {
    for (const JsonCursor& point : points->AsArray()) {
      frame.ground_points.push_back(ReadGroundPoint(point, dataset.camera));
    }
  }
  if (const auto truth = object.Optional("truth")) {
    ObjectReader truth_object(*truth);
    frame.truth = internal::ReadGroundPose(truth_object, /*positive_height=*/true);
    truth_object.Finish();
  }
  object.Finish();
  return frame;
}

Checkerboard ReadCheckerboard(const JsonCursor& cursor, const CameraIntrinsics& camera) {
  ObjectReader object(cursor);
  Checkerboard board;
  const std::vector<JsonCursor> pattern = object.Required("pattern").AsArray(2, 2);
  int* const sizes[2] = {&board.columns, &board.rows};
  for (int k = 0; k < 2; ++k) {
    *sizes[k] = pattern[k].AsInt();
    if (*sizes[k] < 2) {
      pattern[k].Fail("the pattern counts inner corners and must be at least 2, got " +
                      std::to_string(*sizes[k]));
    }
  }
  board.square = object.Required("square").AsPositiveNumber();

  const std::size_t corners_per_view =
      static_cast<std::size_t>(board.columns) * static_cast<std::size_t>(board.rows);
  const std::vector<JsonCursor> views = object.Required("views").AsArray(1);
  for (const JsonCursor& view : views) {
    ObjectReader view_object(view);
    const JsonCursor corners = view_object.Required("corners");
    const std::vector<JsonCursor> elements = corners.AsArray();
    if (elements.size() != corners_per_view) {
      corners.Fail("expected " + std::to_string(corners_per_view) + " corners (pattern " +
                   std::to_string(board.columns) + " x " + std::to_string(board.rows) + "), got " +
                   std::to_string(elements.size()));
    }
    std::vector<Eigen::Vector2d> points;
    points.reserve(elements.size());
    for (const JsonCursor& corner : elements) points.push_back(ReadPixel(corner, camera));
    view_object.Finish();
    board.views.push_back(std::move(points));
  }

  const JsonCursor reference = object.Required("reference_view");
  board.reference_view = reference.AsInt();
  if (board.reference_view < 0 || static_cast<std::size_t>(board.reference_view) >= views.size()) {
    reference.Fail(
        "view " + std::to_string(board.reference_view) + " does not exist: there " +
        (views.size() == 1 ? "is 1 view" : "are " + std::to_string(views.size()) + " views") +
        " (0 to " + std::to_string(views.size() - 1) + ")");
  }
  board.board_origin_on_ground = ReadPair(object.Required("board_origin_on_ground"));
  object.Finish();
  return board;
}

// ---- writing ---------------------------------------------------------------------------------

Json NumberJson(double value, const std::string& path) {
  return Json(FiniteForWriting(value, path));
}

Json PairJson(const Eigen::Vector2d& pair, const std::string& path) {
  Json json = Json::array();
  json.push_back(FiniteForWriting(pair.x(), JsonPathIndex(path, 0)));
  json.push_back(FiniteForWriting(pair.y(), JsonPathIndex(path, 1)));
  return json;
}

Json PairsJson(const std::vector<Eigen::Vector2d>& pairs, const std::string& path) {
  Json json = Json::array();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    json.push_back(PairJson(pairs[k], JsonPathIndex(path, k)));
  }
  return json;
}

Json NumbersJson(const std::vector<double>& numbers, const std::string& path) {
  Json json = Json::array();
  for (std::size_t k = 0; k < numbers.size(); ++k) {
    json.push_back(FiniteForWriting(numbers[k], JsonPathIndex(path, k)));
  }
  return json;
}

Json CameraJson(const CameraIntrinsics& camera) {
  Json json = Json::object();
  json["width"] = camera.width;
  json["height"] = camera.height;
  json["fx"] = NumberJson(camera.fx, "camera.fx");
  json["fy"] = NumberJson(camera.fy, "camera.fy");
  json["cx"] = NumberJson(camera.cx, "camera.cx");
  json["cy"] = NumberJson(camera.cy, "camera.cy");
  if (!camera.distortion.empty()) {
    json["distortion"] = NumbersJson(camera.distortion, "camera.distortion");
  }
  return json;
}

Json LineSetJson(const LineSet& set, const std::string& path) {
  Json json = Json::object();
  json["name"] = set.name;
  json["direction_deg"] = NumberJson(set.direction_deg, JsonPathKey(path, "direction_deg"));
  json["offsets"] = NumbersJson(set.offsets, JsonPathKey(path, "offsets"));
  json["offset_sigma"] = NumberJson(set.offset_sigma, JsonPathKey(path, "offset_sigma"));
  return json;
}

Json FrameJson(const Frame& frame, const std::string& path) {
  Json json = Json::object();
  json["id"] = frame.id;
  if (frame.time) json["time"] = NumberJson(*frame.time, JsonPathKey(path, "time"));
  Json lines = Json::array();
  for (std::size_t k = 0; k < frame.lines.size(); ++k) {
    const LineObservation& line = frame.lines[k];
    const std::string line_path = JsonPathIndex(JsonPathKey(path, "lines"), k);
    Json line_json = Json::object();
    line_json["set"] = line.set;
    line_json["index"] = line.index;
    line_json["points"] = PairsJson(line.points, JsonPathKey(line_path, "points"));
    lines.push_back(std::move(line_json));
  }
  json["lines"] = std::move(lines);
  if (!frame.vanishing_points.empty()) {
    Json points = Json::array();
    for (std::size_t k = 0; k < frame.vanishing_points.size(); ++k) {
      const std::string point_path = JsonPathIndex(JsonPathKey(path, "vanishing_points"), k);
      Json point = Json::object();
      point["set"] = frame.vanishing_points[k].set;
      point["point"] = PairJson(frame.vanishing_points[k].point, JsonPathKey(point_path, "point"));
      points.push_back(std::move(point));
    }
    json["vanishing_points"] = std::move(points);
  }
  if (frame.lateral) json["lateral"] = NumberJson(*frame.lateral, JsonPathKey(path, "lateral"));
  if (!frame.ground_points.empty()) {
    Json points = Json::array();
    for (std::size_t k = 0; k < frame.ground_points.size(); ++k) {
      const std::string point_path = JsonPathIndex(JsonPathKey(path, "ground_points"), k);
      Json point = Json::object();
      point["ground"] = PairJson(frame.ground_points[k].ground, JsonPathKey(point_path, "ground"));
      point["pixel"] = PairJson(frame.ground_points[k].pixel, JsonPathKey(point_path, "pixel"));
      points.push_back(std::move(point));
    }
    json["ground_points"] = std::move(points);
  }
  if (frame.truth) {
    json["truth"] = internal::GroundPoseToJson(*frame.truth, JsonPathKey(path, "truth"));
  }
  return json;
}

Json CheckerboardJson(const Checkerboard& board) {
  Json json = Json::object();
  json["pattern"] = Json::array({board.columns, board.rows});
  json["square"] = NumberJson(board.square, "checkerboard.square");
  json["reference_view"] = board.reference_view;
  json["board_origin_on_ground"] =
      PairJson(board.board_origin_on_ground, "checkerboard.board_origin_on_ground");
  Json views = Json::array();
  for (std::size_t k = 0; k < board.views.size(); ++k) {
    const std::string view_path = JsonPathIndex("checkerboard.views", k);
    Json view = Json::object();
    view["corners"] = PairsJson(board.views[k], JsonPathKey(view_path, "corners"));
    views.push_back(std::move(view));
  }
  json["views"] = std::move(views);
  return json;
}

}  // namespace

Dataset ReadDataset(std::istream& in, const std::string& source) {
  const Json document = internal::ParseJson(in, source);
  ObjectReader root{JsonCursor(document, source)};
  internal::ReadFormatAndVersion(root, kDatasetFormat, kDatasetVersion);

  Dataset dataset;
  dataset.camera = ReadCamera(root.Required("camera"));
  if (const auto position = root.Optional("camera_position")) {
    ObjectReader position_object(*position);
    dataset.camera_x = position_object.NumberOr("x", 0.0);
    position_object.Finish();
  }

  const std::vector<JsonCursor> sets = root.Required("line_sets").AsArray(1);
  std::map<std::string, std::size_t> set_of_name;
  for (std::size_t k = 0; k < sets.size(); ++k) {
    dataset.line_sets.push_back(ReadLineSet(sets[k]));
    const auto [it, inserted] = set_of_name.emplace(dataset.line_sets.back().name, k);
    if (!inserted) {
      ObjectReader(sets[k]).FailAt("name", "line set " + Quoted(it->first) + " is also line_sets[" +
                                               std::to_string(it->second) +
                                               "]: names must be unique");
    }
  }

  const std::vector<JsonCursor> frames = root.Required("frames").AsArray(1);
  std::map<std::string, std::size_t> frame_of_id;
  std::optional<std::size_t> last_timed;  // the last frame before this one that has a time
  for (std::size_t k = 0; k < frames.size(); ++k) {
    dataset.frames.push_back(ReadFrame(frames[k], dataset));
    const Frame& frame = dataset.frames.back();
    const auto [it, inserted] = frame_of_id.emplace(frame.id, k);
    if (!inserted) {
      ObjectReader(frames[k]).FailAt("id", "frame id " + Quoted(frame.id) + " is also frames[" +
                                               std::to_string(it->second) +
                                               "]: ids must be unique");
    }
    if (frame.time) {
      if (last_timed && *frame.time < *dataset.frames[*last_timed].time) {
        ObjectReader(frames[k]).FailAt("time", "time " + FormatNumber(*frame.time) +
                                                   " is before frames[" +
                                                   std::to_string(*last_timed) + "].time " +
                                                   FormatNumber(*dataset.frames[*last_timed].time) +
                                                   ": times must not decrease");
      }
      last_timed = k;
    }
  }

  if (const auto board = root.Optional("checkerboard")) {
    dataset.checkerboard = ReadCheckerboard(*board, dataset.camera);
  }
  root.Finish();
  return dataset;
}

Dataset ReadDatasetFile(const std::string& path) {
  std::ifstream in = internal::OpenInputFile(path, "dataset");
  return ReadDataset(in, path);
}

void WriteDataset(const Dataset& dataset, std::ostream& out) {
  Json root = Json::object();
  root["format"] = kDatasetFormat;
  root["version"] = kDatasetVersion;
  root["camera"] = CameraJson(dataset.camera);
  if (dataset.camera_x != 0.0 || std::signbit(dataset.camera_x)) {
    root["camera_position"] = {{"x", NumberJson(dataset.camera_x, "camera_position.x")}};
  }
  Json sets = Json::array();
  for (std::size_t k = 0; k < dataset.line_sets.size(); ++k) {
    sets.push_back(LineSetJson(dataset.line_sets[k], JsonPathIndex("line_sets", k)));
  }
  root["line_sets"] = std::move(sets);
  Json frames = Json::array();
  for (std::size_t k = 0; k < dataset.frames.size(); ++k) {
    frames.push_back(FrameJson(dataset.frames[k], JsonPathIndex("frames", k)));
  }
  root["frames"] = std::move(frames);
  if (dataset.checkerboard) root["checkerboard"] = CheckerboardJson(*dataset.checkerboard);
  internal::WriteJson(root, out);
}

void WriteDatasetFile(const Dataset& dataset, const std::string& path) {
  std::ostringstream text;
  WriteDataset(dataset, text);  // throws before the file is touched
  internal::WriteTextFile(path, text.str());
}

}  // namespace groundcal
