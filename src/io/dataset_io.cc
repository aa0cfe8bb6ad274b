// Reading and writing dataset files (dataset-format.md, "Dataset").
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <new>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "camera_json.h"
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

// ---- reading: the file's structure (types, required and unknown keys); the rules are
// Dataset::Check's (src/core/dataset_check.cc) -------------------------------------------------

// An [x, y] pair of numbers.
Eigen::Vector2d ReadPair(const JsonCursor& cursor) {
  const std::vector<double> numbers = cursor.AsNumbers(2, 2);
  return {numbers[0], numbers[1]};
}

std::vector<Eigen::Vector2d> ReadPairs(const JsonCursor& cursor) {
  std::vector<Eigen::Vector2d> pairs;
  const std::vector<JsonCursor> elements = cursor.AsArray();
  pairs.reserve(elements.size());
  for (const JsonCursor& element : elements) pairs.push_back(ReadPair(element));
  return pairs;
}

LineSet ReadLineSet(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  LineSet set;
  set.name = object.Required("name").AsString();
  set.direction_deg = object.NumberOr("direction_deg", 0.0);
  set.offsets = object.Required("offsets").AsNumbers();
  set.offset_sigma = object.NumberOr("offset_sigma", 0.0);
  if (const std::optional<JsonCursor> groups = object.Optional("offset_groups")) {
    for (const JsonCursor& group : groups->AsArray()) {
      std::vector<int> lines;
      for (const JsonCursor& line : group.AsArray()) lines.push_back(line.AsInt());
      set.offset_groups.push_back(lines);
    }
  }
  object.Finish();
  return set;
}

VanishingPointObservation ReadVanishingPoint(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  VanishingPointObservation observation;
  observation.set = object.Required("set").AsString();
  observation.point = ReadPair(object.Required("point"));
  object.Finish();
  return observation;
}

LineObservation ReadLine(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  LineObservation line;
  line.set = object.Required("set").AsString();
  line.index = object.Required("index").AsInt();
  line.points = ReadPairs(object.Required("points"));
  object.Finish();
  return line;
}

GroundPointObservation ReadGroundPoint(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  GroundPointObservation observation;
  observation.ground = ReadPair(object.Required("ground"));
  observation.pixel = ReadPair(object.Required("pixel"));
  object.Finish();
  return observation;
}

Frame ReadFrame(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  Frame frame;
  frame.id = object.Required("id").AsString();
  frame.time = object.OptionalNumber("time");
  if (const auto points = object.Optional("vanishing_points")) {
    for (const JsonCursor& point : points->AsArray()) {
      frame.vanishing_points.push_back(ReadVanishingPoint(point));
    }
  }
  frame.image = object.OptionalString("image");
  frame.rejected = object.OptionalString("rejected");
  // A frame detected from an image may have no lines yet (groundcal render writes none).
  if (!frame.image || object.Has("lines")) {
    for (const JsonCursor& line : object.Required("lines").AsArray()) {
      frame.lines.push_back(ReadLine(line));
    }
  }
  frame.lateral = object.OptionalNumber("lateral");
  if (const auto points = object.Optional("ground_points")) {
    for (const JsonCursor& point : points->AsArray()) {
      frame.ground_points.push_back(ReadGroundPoint(point));
    }
  }
  if (const auto truth = object.Optional("truth")) {
    ObjectReader truth_object(*truth);
    frame.truth = internal::ReadGroundPose(truth_object, /*positive_height=*/false);
    truth_object.Finish();
  }
  object.Finish();
  return frame;
}

Checkerboard ReadCheckerboard(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  Checkerboard board;
  const std::vector<JsonCursor> pattern = object.Required("pattern").AsArray(2, 2);
  board.columns = pattern[0].AsInt();
  board.rows = pattern[1].AsInt();
  board.square = object.Required("square").AsNumber();
  for (const JsonCursor& view : object.Required("views").AsArray()) {
    ObjectReader view_object(view);
    board.views.push_back(ReadPairs(view_object.Required("corners")));
    view_object.Finish();
  }
  board.reference_view = object.Required("reference_view").AsInt();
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
  if (!set.offset_groups.empty()) json["offset_groups"] = set.offset_groups;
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
  if (!(frame.image && frame.lines.empty())) json["lines"] = std::move(lines);
  if (frame.image) json["image"] = *frame.image;
  if (frame.rejected) json["rejected"] = *frame.rejected;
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

namespace {

// The root's members before its frames: format, version, camera, camera_position, line sets
// (the caller reads the rest).
Dataset ReadHeaderMembers(ObjectReader& root) {
  internal::ReadFormatAndVersion(root, kDatasetFormat, kDatasetVersion);
  Dataset dataset;
  dataset.camera = internal::ReadCameraJson(root.Required("camera"));
  if (const auto position = root.Optional("camera_position")) {
    ObjectReader position_object(*position);
    dataset.camera_x = position_object.NumberOr("x", 0.0);
    position_object.Finish();
  }
  for (const JsonCursor& set : root.Required("line_sets").AsArray()) {
    dataset.line_sets.push_back(ReadLineSet(set));
  }
  return dataset;
}

// The rest of a dataset document whose frames the parser handed over (`frames`, or `count` of
// them taken one by one; the first error reading one in `frame_error`), in the order in which the
// reader reports a file's problems: the header's, the frames' reading, the checkerboard's, the
// unknown keys; then, with `check`, the rules (Dataset::Check). With `header_only` the frames
// may be missing or empty.
Dataset ReadDatasetRoot(const Json& document, const std::string& source, bool header_only,
                        std::vector<Frame> frames, const std::exception_ptr& frame_error,
                        bool check = true) {
  ObjectReader root{JsonCursor(document, source)};
  Dataset dataset = ReadHeaderMembers(root);
  const std::optional<JsonCursor> frames_json =
      header_only ? root.Optional("frames") : std::optional<JsonCursor>(root.Required("frames"));
  if (frames_json) {
    frames_json->AsArray();  // an array (whose elements went to the parser's consumer)
    if (frame_error) std::rethrow_exception(frame_error);
    dataset.frames = std::move(frames);
  }
  if (const auto board = root.Optional("checkerboard")) {
    dataset.checkerboard = ReadCheckerboard(*board);
  }
  root.Finish();
  if (!check) return dataset;
  if (header_only && dataset.frames.empty()) {
    dataset.CheckHeader(source);
    if (dataset.checkerboard) dataset.checkerboard->Check(dataset.camera, source, "checkerboard");
  } else {
    dataset.Check(source);
  }
  return dataset;
}

// A dataset file; with `header_only` its frames may be missing or empty (a header for frames
// given one at a time), and only the header's rules and those of the frames it has hold.
Dataset ReadDatasetDocument(std::istream& in, const std::string& source, bool header_only) {
  // The frames read one by one as the parser completes each (the document then holds no frame):
  // the memory of the frames themselves and of one frame's JSON, not of the whole document's.
  // A frame's error waits for the header's, which a file gives first and which were reported
  // first when the document was read whole.
  std::vector<Frame> frames;
  std::exception_ptr frame_error;
  const auto each = [&](std::size_t index, Json& element) {
    if (frame_error) return;
    try {
      frames.push_back(ReadFrame(JsonCursor(element, source, JsonPathIndex("frames", index))));
    } catch (const InputError&) {
      frame_error = std::current_exception();
    }
  };
  Json document = internal::ParseJson(in, source, "frames", each);
  const internal::ScopedJsonRelease release(document);
  return ReadDatasetRoot(document, source, header_only, std::move(frames), frame_error);
}

// Frame ids seen, in fixed memory: a Bloom filter of 2^26 bits (8 MiB, allocated on the first id
// and touched only where ids fall, so that a short file costs a few pages), 6 hashes. It never
// misses an id seen; it takes a new id for one seen with a probability of about 4e-7 after 10^6
// ids (so about 0.1 such ids in a 10^6-frame file), which the reader then looks up exactly.
class FrameIdFilter {
 public:
  // Adds `id`; false when it was certainly not added before.
  bool Add(const std::string& id) {
    if (!bits_) {
      bits_.reset(static_cast<std::uint64_t*>(std::calloc(kBits / 64, sizeof(std::uint64_t))));
      if (!bits_) throw std::bad_alloc();
    }
    const std::uint64_t h1 = std::hash<std::string>()(id);
    // A second hash from the first (splitmix64's finaliser), odd so that the probes differ.
    std::uint64_t h2 = h1 + 0x9e3779b97f4a7c15ULL;
    h2 = (h2 ^ (h2 >> 30)) * 0xbf58476d1ce4e5b9ULL;
    h2 = (h2 ^ (h2 >> 27)) * 0x94d049bb133111ebULL;
    h2 = (h2 ^ (h2 >> 31)) | 1;
    bool seen = true;
    for (std::uint64_t k = 0; k < kHashes; ++k) {
      const std::uint64_t bit = (h1 + k * h2) & (kBits - 1);
      std::uint64_t& word = bits_[bit >> 6];
      const std::uint64_t mask = std::uint64_t{1} << (bit & 63);
      if ((word & mask) == 0) {
        seen = false;
        word |= mask;
      }
    }
    return seen;
  }

 private:
  static constexpr std::uint64_t kBits = std::uint64_t{1} << 26;
  static constexpr std::uint64_t kHashes = 6;
  struct Free {
    void operator()(std::uint64_t* p) const { std::free(p); }
  };
  std::unique_ptr<std::uint64_t[], Free> bits_;
};

// The ids the filter took for repeats: at most this many are kept (they are, but for about one in
// ten 10^6-frame files, true repeats, and the first true repeat comes before the others); past it
// the second reading checks every id exactly.
constexpr std::size_t kMaxIdCandidates = 1024;

// The first frame (by index, before `limit`) whose id repeats an earlier one's, reading the file
// again: among `candidates` (the ids the filter took for repeats), or every id when `all`.
// Returns (index, first index, id).
std::optional<std::tuple<std::size_t, std::size_t, std::string>> FindRepeatedId(
    const std::string& path, const std::set<std::string>& candidates, bool all, std::size_t limit) {
  std::ifstream in = internal::OpenInputFile(path, "dataset");
  std::map<std::string, std::size_t> first;
  std::optional<std::tuple<std::size_t, std::size_t, std::string>> found;
  const auto each = [&](std::size_t index, Json& element) {
    if (found || index >= limit || !element.is_object()) return;
    const auto id = element.find("id");
    if (id == element.end() || !id->is_string()) return;
    const std::string& text = id->get_ref<const std::string&>();
    if (!all && candidates.count(text) == 0) return;
    const auto [it, added] = first.emplace(text, index);
    if (!added) found.emplace(index, it->second, text);
  };
  Json document = internal::ParseJson(in, path, "frames", each);
  internal::ReleaseWithoutAllocating(document);
  return found;
}

}  // namespace

Dataset ReadDatasetFileFrames(const std::string& path,
                              const std::function<void(const Dataset& header)>& start,
                              const std::function<void(const Frame& frame)>& each) {
  // A file can be read twice, to confirm a repeated id; a pipe cannot: it keeps its ids.
  std::error_code error;
  const bool regular = std::filesystem::is_regular_file(path, error);
  std::ifstream in = internal::OpenInputFile(path, "dataset");
  const std::string& source = path;

  // Streaming, once the members before the frames give a header whose rules hold; otherwise (a
  // header after the frames, or one with an error) the frames are held and the file read as
  // ReadDatasetFile reads it, which also reports its errors in its order.
  std::optional<Dataset> header;
  std::optional<FrameSequenceCheck> sequence;
  std::vector<Frame> held;
  std::exception_ptr read_error, rule_error;
  std::size_t count = 0, rule_error_index = 0;
  FrameIdFilter filter;
  std::set<std::string> candidates;
  bool all_ids = false;

  const auto on_start = [&](const Json& before) {
    try {
      ObjectReader root{JsonCursor(before, source)};
      if (!root.Has("camera") || !root.Has("line_sets")) return;
      Dataset h = ReadHeaderMembers(root);
      if (const auto board = root.Optional("checkerboard")) {
        h.checkerboard = ReadCheckerboard(*board);
        h.checkerboard->Check(h.camera, source, "checkerboard");
      }
      h.CheckHeader(source);
      header = std::move(h);
    } catch (const InputError&) {
      return;  // reported at the end, in the file's order
    }
    sequence.emplace(*header, source, /*keep_ids=*/!regular);
    start(*header);
  };
  const auto on_frame = [&](std::size_t index, Json& element) {
    if (read_error) return;
    Frame frame;
    try {
      frame = ReadFrame(JsonCursor(element, source, JsonPathIndex("frames", index)));
    } catch (const InputError&) {
      read_error = std::current_exception();
      return;
    }
    ++count;
    if (!header) {
      held.push_back(std::move(frame));
      return;
    }
    if (rule_error) return;
    try {
      sequence->Add(frame);
    } catch (const InputError&) {
      rule_error = std::current_exception();
      rule_error_index = index;
      return;
    }
    if (regular && filter.Add(frame.id)) {
      if (candidates.size() < kMaxIdCandidates) {
        candidates.insert(frame.id);
      } else {
        all_ids = true;
      }
    }
    each(frame);
  };
  Json document = internal::ParseJson(in, source, "frames", on_start, on_frame);
  const internal::ScopedJsonRelease release(document);

  if (!header) {  // read whole
    Dataset dataset = ReadDatasetRoot(document, source, false, std::move(held), read_error);
    const std::vector<Frame> frames = std::move(dataset.frames);
    dataset.frames.clear();
    start(dataset);
    for (const Frame& frame : frames) each(frame);
    return dataset;
  }
  // The file's problems in ReadDatasetFile's order: reading, then the rules.
  Dataset dataset = ReadDatasetRoot(document, source, false, {}, read_error, /*check=*/false);
  dataset.CheckHeader(source);
  // The frames went out with the members before them: a camera_position after the frames would
  // have changed what they were read with (the camera's X). Refused, not used wrongly. (The
  // checkerboard, which groundcal writes after the frames, is no frame's business.)
  if (dataset.camera_x != header->camera_x) {
    internal::FailInput(source, "camera_position",
                        "comes after `frames`, which are read frame by frame with the members "
                        "before them: put it before `frames` (as groundcal writes a dataset)");
  }
  if (count == 0) sequence->Finish();  // "frames: ... at least 1"
  if (!candidates.empty() || all_ids) {
    const std::size_t limit = rule_error ? rule_error_index : count;
    if (const auto repeat = FindRepeatedId(path, candidates, all_ids, limit)) {
      FrameSequenceCheck::FailRepeatedId(source, std::get<0>(*repeat), std::get<2>(*repeat),
                                         std::get<1>(*repeat));
    }
  }
  if (rule_error) std::rethrow_exception(rule_error);
  if (dataset.checkerboard) dataset.checkerboard->Check(dataset.camera, source, "checkerboard");
  return dataset;
}

Dataset ReadDataset(std::istream& in, const std::string& source) {
  return ReadDatasetDocument(in, source, /*header_only=*/false);
}

Dataset ReadDatasetHeaderFile(const std::string& path) {
  std::ifstream in = internal::OpenInputFile(path, "dataset header");
  return ReadDatasetDocument(in, path, /*header_only=*/true);
}

Frame ReadFrameJson(const std::string& text, const std::string& source) {
  Json document = internal::ParseJson(text, source);
  const internal::ScopedJsonRelease release(document);
  return ReadFrame(JsonCursor(document, source));
}

Dataset ReadDatasetFile(const std::string& path) {
  std::ifstream in = internal::OpenInputFile(path, "dataset");
  return ReadDataset(in, path);
}

// ---- DatasetWriter -----------------------------------------------------------------------------

struct DatasetWriter::State {
  State(const Dataset& h, std::ostream& o, std::string s, bool c)
      : header(h), out(o), source(std::move(s)), check(c), sequence(header, source) {}

  // The root's keys before the frames, as WriteDataset orders them.
  Json HeaderJson() const {
    Json root = Json::object();
    root["format"] = kDatasetFormat;
    root["version"] = kDatasetVersion;
    root["camera"] = CameraJson(header.camera);
    if (header.camera_x != 0.0 || std::signbit(header.camera_x)) {
      root["camera_position"] = {{"x", NumberJson(header.camera_x, "camera_position.x")}};
    }
    Json sets = Json::array();
    for (std::size_t k = 0; k < header.line_sets.size(); ++k) {
      sets.push_back(LineSetJson(header.line_sets[k], JsonPathIndex("line_sets", k)));
    }
    root["line_sets"] = std::move(sets);
    return root;
  }

  Dataset header;  // without frames
  std::ostream& out;
  std::string source;
  bool check;
  FrameSequenceCheck sequence;
  std::optional<internal::StreamedJsonRoot> root;  // once the header is checked
  std::size_t count = 0;
  bool finished = false;
};

DatasetWriter::DatasetWriter(const Dataset& header, std::ostream& out, const std::string& source,
                             bool check)
    : state_(std::make_unique<State>(header, out, source, check)) {
  if (!header.frames.empty()) {
    throw Error("DatasetWriter: the header holds frames; give them to Add() one by one");
  }
  if (check) {
    header.CheckHeader(source);
    if (header.checkerboard) header.checkerboard->Check(header.camera, source, "checkerboard");
  }
  state_->root.emplace(state_->HeaderJson(), "frames", out);
}

DatasetWriter::~DatasetWriter() = default;

std::size_t DatasetWriter::frames() const { return state_->count; }

void DatasetWriter::Add(const Frame& frame) {
  State& st = *state_;
  if (st.finished) throw Error("DatasetWriter::Add after Finish");
  // A refused frame is not written and not counted.
  const std::string path = JsonPathIndex("frames", st.count);
  if (st.check) st.sequence.Add(frame);
  Json json = FrameJson(frame, path);
  ++st.count;
  st.root->Add(std::move(json));
  if (!st.out) throw Error("cannot write the dataset: the output stream failed");
}

void DatasetWriter::Finish() {
  State& st = *state_;
  if (st.finished) throw Error("DatasetWriter::Finish called twice");
  st.finished = true;
  if (st.check) st.sequence.Finish();
  Json after = Json::object();
  if (st.header.checkerboard) after["checkerboard"] = CheckerboardJson(*st.header.checkerboard);
  st.root->Finish(after);
  if (!st.out) throw Error("cannot write the dataset: the output stream failed");
}

void WriteDataset(const Dataset& dataset, std::ostream& out) {
  Dataset header;  // all but the frames, without copying them
  header.camera = dataset.camera;
  header.camera_x = dataset.camera_x;
  header.line_sets = dataset.line_sets;
  header.checkerboard = dataset.checkerboard;
  // As before the writer existed: the numbers must be finite (Error otherwise), the rules are
  // the reader's business.
  // Nothing reaches `out` unless the whole dataset can be written.
  std::ostringstream text;
  DatasetWriter writer(header, text, "<dataset>", /*check=*/false);
  for (const Frame& frame : dataset.frames) writer.Add(frame);
  writer.Finish();
  out << text.str();
  out.flush();
  if (!out) throw Error("cannot write JSON: the output stream failed");
}

void WriteDatasetFile(const Dataset& dataset, const std::string& path) {
  std::ostringstream text;
  WriteDataset(dataset, text);  // throws before the file is touched
  internal::WriteTextFile(path, text.str());
}

}  // namespace groundcal
