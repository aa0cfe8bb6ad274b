#include "groundcal/simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <tuple>
#include <utility>

#include "groundcal/error.h"
#include "groundcal/projection.h"
#include "json_reader.h"

namespace groundcal {
namespace {

using internal::FormatNumber;
using internal::Json;
using internal::JsonCursor;
using internal::ObjectReader;

constexpr const char* kScenarioFormat = "groundcal-scenario";
constexpr int kScenarioVersion = 1;

// A raw pixel must undistort back to its ideal pixel within this (px), or it is not emitted:
// it would lie where OpenCV's distortion polynomial folds over, which no real lens shows.
constexpr double kRoundTripPx = 1e-9;
// Samples of a line segment when looking for its visible part (PointSpacing::kVisible), and
// bisection steps that then locate its ends.
constexpr int kVisibilitySamples = 101;
constexpr int kVisibilityBisections = 30;
// How far outside the image (in image sizes) a vanishing point may lie.
constexpr double kVanishingPointWiden = 100.0;
// Attempts to place each non-reference checkerboard view.
constexpr int kPlacementAttempts = 1000;

// ---- seeded randomness, independent of the standard library's distributions ---------------

// splitmix64: decorrelates the streams derived from one seed.
std::uint64_t Mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

enum Stream : std::uint64_t {
  kRoadStream = 1,
  kOffsetStream = 2,
  kFrameStream = 3,
  kBoardPlacementStream = 4,
  kBoardNoiseStream = 5,
};

std::uint64_t StreamSeed(std::uint64_t seed, Stream stream) {
  return Mix(Mix(seed) ^ (0xD1B54A32D192ED03ull * static_cast<std::uint64_t>(stream)));
}

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  // Uniform in [0, 1), from the top 53 bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1p-53; }
  double Uniform(double a, double b) { return a + (b - a) * Uniform(); }
  // Standard normal, Box-Muller (one value per two uniforms).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  std::mt19937_64 engine_;
};

// ---- validation ------------------------------------------------------------------------------

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw InputError(path + ": " + what);
}

std::string Index(const std::string& path, size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

void CheckFinite(const std::string& path, double value) {
  if (!std::isfinite(value)) Fail(path, "must be finite, got " + FormatNumber(value));
}

void CheckPositive(const std::string& path, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    Fail(path, "must be a finite number > 0, got " + FormatNumber(value));
  }
}

void CheckNonNegative(const std::string& path, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    Fail(path, "must be a finite number >= 0, got " + FormatNumber(value));
  }
}

bool DefaultVanishingPoint(Situation situation) {
  return situation == Situation::kA || situation == Situation::kC;
}

bool DefaultLateralKnown(Situation situation) {
  return situation == Situation::kC || situation == Situation::kD;
}

bool TwoLineSituation(Situation situation) {
  return situation == Situation::kC || situation == Situation::kD;
}

// Whether a set's direction is parallel to X (0 or 180 degrees, up to rounding).
bool ParallelToX(double direction_deg) {
  const double r = std::remainder(direction_deg, 180.0);
  return std::abs(r) < 1e-12;
}

// The lines of each set that are observed (situations a..d).
std::vector<std::vector<int>> ObservedLines(const Scenario& s) {
  std::vector<std::vector<int>> lines(s.line_sets.size());
  if (s.observation.situation == Situation::kE) return lines;
  // The camera at rest, for "the two lines nearest the camera".
  const Eigen::Vector3d camera(s.mount.x, s.mount.lateral, s.mount.height);
  for (size_t i = 0; i < s.line_sets.size(); ++i) {
    const LineSet& set = s.line_sets[i];
    const auto listed = s.observation.lines.find(set.name);
    if (listed != s.observation.lines.end()) {
      lines[i] = listed->second;
      continue;
    }
    std::vector<int> all(set.offsets.size());
    for (size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
    if (TwoLineSituation(s.observation.situation)) {
      const double camera_offset = set.Normal().dot(camera);
      std::stable_sort(all.begin(), all.end(), [&](int a, int b) {
        return std::abs(set.offsets[a] - camera_offset) < std::abs(set.offsets[b] - camera_offset);
      });
      all.resize(std::min<size_t>(2, all.size()));
      std::sort(all.begin(), all.end());
    }
    lines[i] = all;
  }
  return lines;
}

std::vector<double> RectangleY(const Scenario& s) {
  if (!s.observation.rectangle_y.empty() || s.line_sets.empty()) return s.observation.rectangle_y;
  const std::vector<double>& offsets = s.line_sets.front().offsets;
  return std::vector<double>(offsets.begin(),
                             offsets.begin() + std::min<size_t>(3, offsets.size()));
}

void CheckCamera(const CameraIntrinsics& camera) {
  if (camera.width <= 0) Fail("camera.width", "must be > 0, got " + std::to_string(camera.width));
  if (camera.height <= 0) {
    Fail("camera.height", "must be > 0, got " + std::to_string(camera.height));
  }
  CheckPositive("camera.fx", camera.fx);
  CheckPositive("camera.fy", camera.fy);
  CheckFinite("camera.cx", camera.cx);
  CheckFinite("camera.cy", camera.cy);
  const size_t n = camera.distortion.size();
  if (!(n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14)) {
    Fail("camera.distortion",
         "OpenCV takes 0, 4, 5, 8, 12 or 14 coefficients, got " + std::to_string(n));
  }
  for (size_t k = 0; k < n; ++k) CheckFinite(Index("camera.distortion", k), camera.distortion[k]);
}

void CheckWander(const std::string& path, const Wander& wander, const std::string& amplitude_key) {
  CheckNonNegative(path + "." + amplitude_key, wander.amplitude);
  CheckPositive(path + ".wavelength", wander.wavelength);
  CheckFinite(path + ".phase_deg", wander.phase_deg);
}

}  // namespace

GroundPose MountOptions::Pose() const {
  GroundPose pose;
  pose.yaw = yaw;
  pose.pitch = pitch;
  pose.roll = roll;
  pose.height = height;
  pose.lateral = lateral;
  pose.x = x;
  return pose;
}

void Scenario::Check() const {
  CheckCamera(camera);

  CheckFinite("mount.yaw", mount.yaw);
  if (!(std::isfinite(mount.pitch) && std::abs(mount.pitch) < 90.0)) {
    Fail("mount.pitch", "must be within (-90, 90) deg, got " + FormatNumber(mount.pitch));
  }
  CheckFinite("mount.roll", mount.roll);
  CheckPositive("mount.height", mount.height);
  CheckFinite("mount.lateral", mount.lateral);
  CheckFinite("mount.x", mount.x);

  CheckPositive("vehicle.wheelbase", vehicle.wheelbase);
  CheckPositive("vehicle.track", vehicle.track);

  road.Check();

  CheckNonNegative("drive.speed", drive.speed);
  CheckPositive("drive.fps", drive.fps);
  if (drive.frames < 1 || drive.frames > 1000000) {
    Fail("drive.frames", "must be in [1, 1000000], got " + std::to_string(drive.frames));
  }
  CheckFinite("drive.start_x", drive.start_x);
  CheckWander("drive.lateral_wander", drive.lateral_wander, "amplitude");
  CheckWander("drive.heading_wander", drive.heading_wander, "amplitude_deg");

  if (line_sets.empty()) Fail("line_sets", "needs at least one line set");
  std::set<std::string> names;
  for (size_t i = 0; i < line_sets.size(); ++i) {
    const LineSet& set = line_sets[i];
    const std::string path = Index("line_sets", i);
    if (set.name.empty()) Fail(path + ".name", "must not be empty");
    if (!names.insert(set.name).second) {
      Fail(path + ".name", "\"" + set.name + "\" is used by an earlier line set");
    }
    CheckFinite(path + ".direction_deg", set.direction_deg);
    if (drive.ground_frame == GroundFrame::kVehicle && !ParallelToX(set.direction_deg)) {
      Fail(path + ".direction_deg",
           "drive.ground_frame \"vehicle\" needs every line set parallel to X (0 or 180 deg), "
           "got " +
               FormatNumber(set.direction_deg) + "; use \"road\"");
    }
    if (set.offsets.size() < 2) {
      Fail(path + ".offsets",
           "needs at least 2 offsets, got " + std::to_string(set.offsets.size()));
    }
    for (size_t k = 0; k < set.offsets.size(); ++k) {
      CheckFinite(Index(path + ".offsets", k), set.offsets[k]);
      for (size_t j = 0; j < k; ++j) {
        if (set.offsets[j] == set.offsets[k]) {
          Fail(Index(path + ".offsets", k),
               "equals offsets[" + std::to_string(j) + "]; offsets must be distinct");
        }
      }
    }
    CheckNonNegative(path + ".offset_sigma", set.offset_sigma);
  }

  const ObservationOptions& o = observation;
  const Situation situation = o.situation;
  if (situation == Situation::kAuto) {
    Fail("observation.situation", "must be one of \"a\" .. \"e\"");
  }
  const bool vanishing_point = o.vanishing_point.value_or(DefaultVanishingPoint(situation));
  if (o.points_per_line < 1) {
    Fail("observation.points_per_line", "must be >= 1, got " + std::to_string(o.points_per_line));
  }
  if (situation != Situation::kE && !vanishing_point && o.points_per_line < 2) {
    Fail("observation.points_per_line",
         "must be >= 2 without a vanishing point (a line needs two points), got " +
             std::to_string(o.points_per_line));
  }
  CheckFinite("observation.range[0]", o.range_near);
  CheckFinite("observation.range[1]", o.range_far);
  if (!(o.range_far > o.range_near)) {
    Fail("observation.range", "must be [near, far] with near < far, got [" +
                                  FormatNumber(o.range_near) + ", " + FormatNumber(o.range_far) +
                                  "]");
  }
  CheckPositive("observation.half_width", o.half_width);
  CheckNonNegative("observation.sigma_px", o.sigma_px);
  if (!(o.outlier_fraction >= 0.0 && o.outlier_fraction <= 1.0)) {
    Fail("observation.outlier_fraction",
         "must be in [0, 1], got " + FormatNumber(o.outlier_fraction));
  }
  CheckNonNegative("observation.outlier_px[0]", o.outlier_min_px);
  CheckNonNegative("observation.outlier_px[1]", o.outlier_max_px);
  if (o.outlier_max_px < o.outlier_min_px) {
    Fail("observation.outlier_px", "must be [min, max] with min <= max");
  }
  if (o.vanishing_point_sigma_px) {
    CheckNonNegative("observation.vanishing_point_sigma_px", *o.vanishing_point_sigma_px);
  }
  CheckNonNegative("observation.lateral_sigma", o.lateral_sigma);
  if (o.pixel_decimals && (*o.pixel_decimals < 0 || *o.pixel_decimals > 12)) {
    Fail("observation.pixel_decimals",
         "must be in [0, 12], got " + std::to_string(*o.pixel_decimals));
  }

  for (const auto& [name, indices] : o.lines) {
    const std::string path = internal::JsonPathKey("observation.lines", name);
    const auto set = std::find_if(line_sets.begin(), line_sets.end(),
                                  [&](const LineSet& l) { return l.name == name; });
    if (set == line_sets.end()) Fail(path, "no line set is called \"" + name + "\"");
    std::set<int> seen;
    for (size_t k = 0; k < indices.size(); ++k) {
      const int index = indices[k];
      if (index < 0 || index >= static_cast<int>(set->offsets.size())) {
        Fail(Index(path, k), "line index " + std::to_string(index) +
                                 " is out of range (the set has " +
                                 std::to_string(set->offsets.size()) + " lines)");
      }
      if (!seen.insert(index).second) Fail(Index(path, k), "line listed twice");
    }
  }
  if (situation != Situation::kE) {
    const std::vector<std::vector<int>> observed = ObservedLines(*this);
    for (size_t i = 0; i < line_sets.size(); ++i) {
      const size_t n = observed[i].size();
      const std::string where = o.lines.count(line_sets[i].name) > 0
                                    ? internal::JsonPathKey("observation.lines", line_sets[i].name)
                                    : Index("line_sets", i) + ".offsets";
      if (TwoLineSituation(situation) && n != 2) {
        Fail(where, std::string("situation ") + SituationName(situation) +
                        " observes exactly 2 lines per set, got " + std::to_string(n));
      }
      if (!TwoLineSituation(situation) && n < 3) {
        Fail(where, std::string("situation ") + SituationName(situation) +
                        " observes at least 3 lines per set, got " + std::to_string(n));
      }
    }
  }

  CheckFinite("observation.rectangle.ahead[0]", o.rectangle_ahead[0]);
  CheckFinite("observation.rectangle.ahead[1]", o.rectangle_ahead[1]);
  if (situation == Situation::kE) {
    if (o.rectangle_ahead[0] == o.rectangle_ahead[1]) {
      Fail("observation.rectangle.ahead", "the two distances must differ");
    }
    const std::vector<double> ys = RectangleY(*this);
    const std::string path = "observation.rectangle.y";
    if (ys.size() != 3) {
      Fail(path,
           "situation e needs 3 lines (give rectangle.y, or a first line set with >= 3 "
           "offsets), got " +
               std::to_string(ys.size()));
    }
    for (size_t k = 0; k < ys.size(); ++k) {
      CheckFinite(Index(path, k), ys[k]);
      for (size_t j = 0; j < k; ++j) {
        if (ys[j] == ys[k]) Fail(Index(path, k), "the three Y values must be distinct");
      }
    }
  }
  for (size_t k = 0; k < o.markers.size(); ++k) {
    CheckFinite(Index(Index("observation.markers", k), 0), o.markers[k].x());
    CheckFinite(Index(Index("observation.markers", k), 1), o.markers[k].y());
  }

  if (checkerboard) {
    const CheckerboardOptions& c = *checkerboard;
    if (c.columns < 2 || c.rows < 2) {
      Fail("checkerboard.pattern", "needs at least 2 x 2 inner corners, got [" +
                                       std::to_string(c.columns) + ", " + std::to_string(c.rows) +
                                       "]");
    }
    CheckPositive("checkerboard.square", c.square);
    if (c.views < 1 || c.views > 10000) {
      Fail("checkerboard.views", "must be in [1, 10000], got " + std::to_string(c.views));
    }
    CheckNonNegative("checkerboard.sigma_px", c.sigma_px);
    if (c.board_origin_on_ground) {
      CheckFinite("checkerboard.board_origin_on_ground[0]", c.board_origin_on_ground->x());
      CheckFinite("checkerboard.board_origin_on_ground[1]", c.board_origin_on_ground->y());
    }
    CheckNonNegative("checkerboard.max_shift[0]", c.max_shift_x);
    CheckNonNegative("checkerboard.max_shift[1]", c.max_shift_y);
    CheckNonNegative("checkerboard.max_rotation_deg", c.max_rotation_deg);
    CheckNonNegative("checkerboard.margin_px", c.margin_px);
  }
}

// ---- reading ---------------------------------------------------------------------------------

namespace {

Wander ReadWander(ObjectReader& object, const std::string& amplitude_key) {
  Wander wander;
  wander.amplitude = object.NumberOr(amplitude_key, wander.amplitude);
  wander.wavelength = object.NumberOr("wavelength", wander.wavelength);
  wander.phase_deg = object.NumberOr("phase_deg", wander.phase_deg);
  object.Finish();
  return wander;
}

template <typename Enum>
Enum ReadEnum(const JsonCursor& cursor, const std::vector<std::pair<std::string, Enum>>& names) {
  const std::string value = cursor.AsString();
  std::string known;
  for (const auto& [name, e] : names) {
    if (name == value) return e;
    known += (known.empty() ? "\"" : ", \"") + name + "\"";
  }
  cursor.Fail("expected one of " + known + ", got " + internal::DescribeJson(cursor.json()));
}

std::pair<double, double> ReadPair(const JsonCursor& cursor) {
  const std::vector<double> values = cursor.AsNumbers(2, 2);
  return {values[0], values[1]};
}

Eigen::Vector2d ReadPoint(const JsonCursor& cursor) {
  const auto [x, y] = ReadPair(cursor);
  return Eigen::Vector2d(x, y);
}

CameraIntrinsics ReadCamera(ObjectReader camera) {
  CameraIntrinsics c;
  c.width = camera.Required("width").AsInt();
  c.height = camera.Required("height").AsInt();
  c.fx = camera.Required("fx").AsNumber();
  c.fy = camera.Required("fy").AsNumber();
  c.cx = camera.Required("cx").AsNumber();
  c.cy = camera.Required("cy").AsNumber();
  if (const auto d = camera.Optional("distortion")) c.distortion = d->AsNumbers();
  camera.Finish();
  return c;
}

MountOptions ReadMount(ObjectReader mount) {
  MountOptions m;
  m.yaw = mount.NumberOr("yaw", m.yaw);
  m.pitch = mount.NumberOr("pitch", m.pitch);
  m.roll = mount.NumberOr("roll", m.roll);
  m.height = mount.Required("height").AsNumber();
  m.lateral = mount.NumberOr("lateral", m.lateral);
  m.x = mount.NumberOr("x", m.x);
  mount.Finish();
  return m;
}

VehicleOptions ReadVehicle(ObjectReader vehicle) {
  VehicleOptions v;
  v.wheelbase = vehicle.NumberOr("wheelbase", v.wheelbase);
  v.track = vehicle.NumberOr("track", v.track);
  vehicle.Finish();
  return v;
}

void ReadRoad(ObjectReader road, Scenario* s) {
  RoadOptions& r = s->road;
  if (const auto type = road.Optional("type")) {
    r.type = ReadEnum<RoadType>(*type, {{"flat", RoadType::kFlat},
                                        {"sinusoids", RoadType::kSinusoids},
                                        {"iso8608", RoadType::kIso8608}});
  }
  if (const auto v = road.OptionalBool("lines_on_profile")) s->lines_on_profile = *v;
  // Keys of another road type are refused with a message that says so.
  const auto only_with = [&](const char* key, RoadType type, const char* type_name) {
    if (r.type != type && road.Has(key)) {
      road.FailAt(key, std::string("only with \"type\": \"") + type_name + "\"");
    }
  };
  only_with("sinusoids", RoadType::kSinusoids, "sinusoids");
  for (const char* key : {"class", "band", "length"}) {
    only_with(key, RoadType::kIso8608, "iso8608");
  }
  if (r.type == RoadType::kSinusoids) {
    for (const JsonCursor& item : road.Required("sinusoids").AsArray(1)) {
      ObjectReader object(item);
      Sinusoid sinusoid;
      sinusoid.amplitude = object.Required("amplitude").AsNumber();
      sinusoid.wavelength = object.Required("wavelength").AsNumber();
      sinusoid.phase_deg = object.NumberOr("phase_deg", sinusoid.phase_deg);
      if (const auto track = object.Optional("track")) {
        sinusoid.track = ReadEnum<TrackSelection>(*track, {{"both", TrackSelection::kBoth},
                                                           {"left", TrackSelection::kLeft},
                                                           {"right", TrackSelection::kRight}});
      }
      object.Finish();
      r.sinusoids.push_back(sinusoid);
    }
  } else if (r.type == RoadType::kIso8608) {
    const JsonCursor cls = road.Required("class");
    const std::string name = cls.AsString();
    if (name.size() != 1 || name[0] < 'A' || name[0] > 'H') {
      cls.Fail("expected an ISO 8608 class \"A\" .. \"H\", got " +
               internal::DescribeJson(cls.json()));
    }
    r.iso_class = name[0];
    if (const auto band = road.Optional("band")) {
      std::tie(r.band_min, r.band_max) = ReadPair(*band);
    }
    r.length = road.NumberOr("length", r.length);
  }
  road.Finish();
}

DriveOptions ReadDrive(ObjectReader drive) {
  DriveOptions d;
  d.speed = drive.NumberOr("speed", d.speed);
  d.fps = drive.NumberOr("fps", d.fps);
  if (const auto frames = drive.Optional("frames")) d.frames = frames->AsInt();
  d.start_x = drive.NumberOr("start_x", d.start_x);
  if (const auto frame = drive.Optional("ground_frame")) {
    d.ground_frame = ReadEnum<GroundFrame>(
        *frame, {{"vehicle", GroundFrame::kVehicle}, {"road", GroundFrame::kRoad}});
  }
  if (const auto w = drive.Optional("lateral_wander")) {
    ObjectReader object(*w);
    d.lateral_wander = ReadWander(object, "amplitude");
  }
  if (const auto w = drive.Optional("heading_wander")) {
    ObjectReader object(*w);
    d.heading_wander = ReadWander(object, "amplitude_deg");
  }
  drive.Finish();
  return d;
}

std::vector<LineSet> ReadLineSets(const JsonCursor& cursor) {
  std::vector<LineSet> sets;
  for (const JsonCursor& item : cursor.AsArray(1)) {
    ObjectReader object(item);
    LineSet set;
    set.name = object.Required("name").AsNonEmptyString();
    set.direction_deg = object.NumberOr("direction_deg", set.direction_deg);
    set.offsets = object.Required("offsets").AsNumbers(2);
    set.offset_sigma = object.NumberOr("offset_sigma", set.offset_sigma);
    object.Finish();
    sets.push_back(std::move(set));
  }
  return sets;
}

ObservationOptions ReadObservation(ObjectReader observation) {
  ObservationOptions o;
  if (const auto situation = observation.Optional("situation")) {
    o.situation = ReadEnum<Situation>(*situation, {{"a", Situation::kA},
                                                   {"b", Situation::kB},
                                                   {"c", Situation::kC},
                                                   {"d", Situation::kD},
                                                   {"e", Situation::kE}});
  }
  if (const auto n = observation.Optional("points_per_line")) o.points_per_line = n->AsInt();
  if (const auto range = observation.Optional("range")) {
    std::tie(o.range_near, o.range_far) = ReadPair(*range);
  }
  o.half_width = observation.NumberOr("half_width", o.half_width);
  if (const auto spacing = observation.Optional("spacing")) {
    o.spacing = ReadEnum<PointSpacing>(
        *spacing, {{"range", PointSpacing::kRange}, {"visible", PointSpacing::kVisible}});
  }
  o.sigma_px = observation.NumberOr("sigma_px", o.sigma_px);
  o.outlier_fraction = observation.NumberOr("outlier_fraction", o.outlier_fraction);
  if (const auto size = observation.Optional("outlier_px")) {
    std::tie(o.outlier_min_px, o.outlier_max_px) = ReadPair(*size);
  }
  o.vanishing_point = observation.OptionalBool("vanishing_point");
  o.vanishing_point_sigma_px = observation.OptionalNumber("vanishing_point_sigma_px");
  o.lateral_known = observation.OptionalBool("lateral_known");
  o.lateral_sigma = observation.NumberOr("lateral_sigma", o.lateral_sigma);
  o.pixel_decimals = observation.OptionalInt("pixel_decimals");
  if (const auto lines = observation.Optional("lines")) {
    ObjectReader object(*lines);
    for (const auto& item : lines->json().items()) {
      const std::string& name = item.key();
      if (name.rfind("x-", 0) == 0) continue;
      std::vector<int> indices;
      for (const JsonCursor& index : object.Required(name).AsArray(1)) {
        indices.push_back(index.AsInt());
      }
      o.lines[name] = indices;
    }
    object.Finish();
  }
  if (const auto rectangle = observation.Optional("rectangle")) {
    ObjectReader object(*rectangle);
    if (const auto ahead = object.Optional("ahead")) {
      const auto [a, b] = ReadPair(*ahead);
      o.rectangle_ahead = {a, b};
    }
    if (const auto y = object.Optional("y")) o.rectangle_y = y->AsNumbers(3, 3);
    object.Finish();
  }
  if (const auto markers = observation.Optional("markers")) {
    for (const JsonCursor& marker : markers->AsArray()) o.markers.push_back(ReadPoint(marker));
  }
  observation.Finish();
  return o;
}

CheckerboardOptions ReadCheckerboard(ObjectReader board) {
  CheckerboardOptions c;
  if (const auto pattern = board.Optional("pattern")) {
    const std::vector<JsonCursor> n = pattern->AsArray(2, 2);
    c.columns = n[0].AsInt();
    c.rows = n[1].AsInt();
  }
  c.square = board.NumberOr("square", c.square);
  if (const auto views = board.Optional("views")) c.views = views->AsInt();
  c.sigma_px = board.NumberOr("sigma_px", c.sigma_px);
  if (const auto origin = board.Optional("board_origin_on_ground")) {
    c.board_origin_on_ground = ReadPoint(*origin);
  }
  if (const auto shift = board.Optional("max_shift")) {
    std::tie(c.max_shift_x, c.max_shift_y) = ReadPair(*shift);
  }
  c.max_rotation_deg = board.NumberOr("max_rotation_deg", c.max_rotation_deg);
  c.margin_px = board.NumberOr("margin_px", c.margin_px);
  board.Finish();
  return c;
}

}  // namespace

Scenario ReadScenario(std::istream& in, const std::string& source) {
  const Json document = internal::ParseJson(in, source);
  ObjectReader root(JsonCursor(document, source));
  internal::ReadFormatAndVersion(root, kScenarioFormat, kScenarioVersion);
  Scenario s;
  if (const auto name = root.OptionalString("name")) s.name = *name;
  if (const auto seed = root.Optional("seed")) s.seed = seed->AsUInt64();
  s.camera = ReadCamera(ObjectReader(root.Required("camera")));
  s.mount = ReadMount(ObjectReader(root.Required("mount")));
  if (const auto v = root.Optional("vehicle")) s.vehicle = ReadVehicle(ObjectReader(*v));
  if (const auto v = root.Optional("road")) ReadRoad(ObjectReader(*v), &s);
  if (const auto v = root.Optional("drive")) s.drive = ReadDrive(ObjectReader(*v));
  s.line_sets = ReadLineSets(root.Required("line_sets"));
  if (const auto v = root.Optional("observation"))
    s.observation = ReadObservation(ObjectReader(*v));
  if (const auto v = root.Optional("checkerboard"))
    s.checkerboard = ReadCheckerboard(ObjectReader(*v));
  root.Finish();
  try {
    s.Check();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  return s;
}

Scenario ReadScenarioFile(const std::string& path) {
  std::ifstream in = internal::OpenInputFile(path, "scenario");
  return ReadScenario(in, path);
}

// ---- the vehicle on the road -----------------------------------------------------------------

FrameMotion VehicleOnRoad(const RoadProfile& road, const VehicleOptions& vehicle, double x,
                          double y, double heading_deg) {
  FrameMotion m;
  m.x = x;
  m.y = y;
  m.heading_deg = heading_deg;
  const double psi = heading_deg * kDegToRad;
  const Eigen::Vector2d forward(std::cos(psi), std::sin(psi));
  const Eigen::Vector2d left(-forward.y(), forward.x());
  const Eigen::Vector2d rear(x, y);
  const Eigen::Vector2d half_track = 0.5 * vehicle.track * left;
  const Eigen::Vector2d front = rear + vehicle.wheelbase * forward;
  const std::array<Eigen::Vector2d, 4> wheels = {rear + half_track, rear - half_track,
                                                 front + half_track, front - half_track};
  for (size_t i = 0; i < 4; ++i) {
    m.contacts[i] = SurfaceElevation(road, vehicle.track, wheels[i].x(), wheels[i].y());
  }
  const auto& z = m.contacts;  // rear-left, rear-right, front-left, front-right
  // The least-squares plane through the four corners of the wheel rectangle: its slopes along
  // the heading and across it are differences of the axle and side means.
  m.heave = 0.25 * (z[0] + z[1] + z[2] + z[3]);
  const double slope_forward = ((z[2] + z[3]) - (z[0] + z[1])) / (2.0 * vehicle.wheelbase);
  const double slope_left = ((z[0] + z[2]) - (z[1] + z[3])) / (2.0 * vehicle.track);
  const double pitch = std::atan(slope_forward);
  // The body's left axis Rz Ry(-pitch) Rx(roll) e_y lies in the plane when
  // tan(roll) = slope_left * cos(pitch).
  const double roll = std::atan(slope_left * std::cos(pitch));
  m.pitch_deg = pitch * kRadToDeg;
  m.roll_deg = roll * kRadToDeg;
  return m;
}

GroundFromCamera CameraInRoadFrame(const MountOptions& mount, const VehicleOptions& vehicle,
                                   const FrameMotion& motion) {
  // The body rotation has the GroundFromCameraRotation form without the axis swap N.
  const Eigen::Matrix3d body_rotation =
      GroundFromCameraRotation(motion.heading_deg * kDegToRad, motion.pitch_deg * kDegToRad,
                               motion.roll_deg * kDegToRad) *
      CameraAxesInGround().transpose();
  const double psi = motion.heading_deg * kDegToRad;
  const Eigen::Vector3d centre(motion.x + 0.5 * vehicle.wheelbase * std::cos(psi),
                               motion.y + 0.5 * vehicle.wheelbase * std::sin(psi), motion.heave);
  // The body origin (the rear axle centre, on the body plane) from the body centre.
  const Eigen::Vector3d body_origin =
      centre - body_rotation * Eigen::Vector3d(0.5 * vehicle.wheelbase, 0.0, 0.0);
  const GroundFromCamera body_from_camera = GroundFromCamera::FromPose(mount.Pose(), mount.x);
  GroundFromCamera camera;
  camera.rotation = body_rotation * body_from_camera.rotation;
  camera.translation = body_origin + body_rotation * body_from_camera.translation;
  return camera;
}

// ---- observing -------------------------------------------------------------------------------

namespace {

struct Context {
  const Scenario& scenario;
  const CameraIntrinsics& camera;
  Eigen::Matrix3d K;
  const RoadProfile& road;
};

// The ideal pixel of a point of G (on the road surface when z != 0).
std::optional<Eigen::Vector2d> Project(const Eigen::Matrix3d& K, const GroundFromCamera& pose,
                                       const Eigen::Vector3d& point) {
  if (point.z() == 0.0) return ProjectGroundPoint(K, pose, point.head<2>());
  // A point at height z seen from the camera is the ground point seen from a camera z lower.
  GroundFromCamera lowered = pose;
  lowered.translation.z() -= point.z();
  return ProjectGroundPoint(K, lowered, point.head<2>());
}

// The raw pixels of ideal pixels, or nullopt where the camera model cannot be trusted: ideal
// pixels outside the image widened by `widen` image sizes on each side, and raw pixels that do
// not undistort back to their ideal pixel (the distortion polynomial folding over).
std::vector<std::optional<Eigen::Vector2d>> RawPixels(
    const CameraIntrinsics& camera, const std::vector<std::optional<Eigen::Vector2d>>& ideal,
    double widen) {
  std::vector<std::optional<Eigen::Vector2d>> raw(ideal.size());
  std::vector<Eigen::Vector2d> inside;
  std::vector<size_t> where;
  const double w = camera.width, h = camera.height;
  for (size_t i = 0; i < ideal.size(); ++i) {
    if (!ideal[i]) continue;
    const Eigen::Vector2d& p = *ideal[i];
    if (p.x() >= -widen * w && p.x() <= (1.0 + widen) * w && p.y() >= -widen * h &&
        p.y() <= (1.0 + widen) * h) {
      inside.push_back(p);
      where.push_back(i);
    }
  }
  if (inside.empty()) return raw;
  if (!camera.HasDistortion()) {
    for (size_t k = 0; k < inside.size(); ++k) raw[where[k]] = inside[k];
    return raw;
  }
  const std::vector<Eigen::Vector2d> distorted = DistortPixels(camera, inside);
  const std::vector<Eigen::Vector2d> back = UndistortPixels(camera, distorted);
  for (size_t k = 0; k < inside.size(); ++k) {
    if ((back[k] - inside[k]).norm() <= kRoundTripPx) raw[where[k]] = distorted[k];
  }
  return raw;
}

// Rounds a raw pixel to observation.pixel_decimals decimals (shorter files), if set.
Eigen::Vector2d Quantize(const Context& c, const Eigen::Vector2d& pixel) {
  const std::optional<int>& decimals = c.scenario.observation.pixel_decimals;
  if (!decimals) return pixel;
  // An integer divided by a power of ten is the double nearest to the decimal number, which
  // the writer then prints with no more digits than `decimals`.
  const double scale = std::pow(10.0, *decimals);
  return Eigen::Vector2d(std::round(pixel.x() * scale) / scale,
                         std::round(pixel.y() * scale) / scale);
}

bool InImage(const CameraIntrinsics& camera, const Eigen::Vector2d& p, double margin = 0.0) {
  return p.x() >= margin && p.x() <= camera.width - 1.0 - margin && p.y() >= margin &&
         p.y() <= camera.height - 1.0 - margin;
}

// The interval of s where lo <= alpha + beta s <= hi; nullopt when empty, infinite bounds when
// beta is (nearly) 0 and alpha is inside.
std::optional<std::pair<double, double>> LinearInterval(double alpha, double beta, double lo,
                                                        double hi) {
  if (std::abs(beta) < 1e-12) {
    if (alpha >= lo && alpha <= hi) {
      return std::make_pair(-std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::infinity());
    }
    return std::nullopt;
  }
  double a = (lo - alpha) / beta, b = (hi - alpha) / beta;
  if (a > b) std::swap(a, b);
  return std::make_pair(a, b);
}

std::vector<double> Linspace(double a, double b, int n) {
  if (n == 1) return {0.5 * (a + b)};
  std::vector<double> values(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) values[static_cast<size_t>(i)] = a + (b - a) * i / (n - 1);
  return values;
}

// One frame's pose and its road.
struct FrameGeometry {
  GroundFromCamera pose;  // in G (of the dataset), as a reader rebuilds it from truth
  double ground_origin_x = 0.0;
};

// The point of G at (x, y), on the road surface when lines lie on the profile.
Eigen::Vector3d PointOnGround(const Context& c, const FrameGeometry& g, double x, double y) {
  const double z = c.scenario.lines_on_profile ? SurfaceElevation(c.road, c.scenario.vehicle.track,
                                                                  x + g.ground_origin_x, y)
                                               : 0.0;
  return Eigen::Vector3d(x, y, z);
}

// The observed line k of `set` (true offset `offset`) in one frame: raw pixels, near to far.
std::vector<Eigen::Vector2d> ObserveLine(const Context& c, const FrameGeometry& g,
                                         const LineSet& set, double offset, Random& rng) {
  const ObservationOptions& o = c.scenario.observation;
  const Eigen::Vector3d u = set.Direction(), w = set.Normal();
  const Eigen::Vector3d& t = g.pose.translation;
  // X(s) = offset w.x + s u.x, Y(s) = offset w.y + s u.y inside the observed region.
  const auto along_x = LinearInterval(offset * w.x() - t.x(), u.x(), o.range_near, o.range_far);
  const auto along_y = LinearInterval(offset * w.y() - t.y(), u.y(), -o.half_width, o.half_width);
  std::vector<double> params;
  if (along_x && along_y) {
    const double s0 = std::max(along_x->first, along_y->first);
    const double s1 = std::min(along_x->second, along_y->second);
    if (s0 <= s1) {
      double a = s0, b = s1;
      bool any = true;
      if (o.spacing == PointSpacing::kVisible) {
        // Whether the point at s is seen: inside the image by a margin that noise (3 sigma)
        // rarely crosses, so that the end points of the visible part are kept.
        const double margin = 3.0 * o.sigma_px;
        const auto seen = [&](const std::vector<double>& at) {
          std::vector<std::optional<Eigen::Vector2d>> ideal;
          for (double s : at) {
            const Eigen::Vector3d p = offset * w + s * u;
            ideal.push_back(Project(c.K, g.pose, PointOnGround(c, g, p.x(), p.y())));
          }
          const auto raw = RawPixels(c.camera, ideal, 0.5);
          std::vector<bool> result;
          for (const auto& r : raw) result.push_back(r && InImage(c.camera, *r, margin));
          return result;
        };
        const std::vector<double> samples = Linspace(s0, s1, kVisibilitySamples);
        const std::vector<bool> visible = seen(samples);
        int first = -1, last = -1;
        for (int i = 0; i < kVisibilitySamples; ++i) {
          if (visible[static_cast<size_t>(i)]) {
            if (first < 0) first = i;
            last = i;
          }
        }
        any = first >= 0;
        if (any) {
          // Bisection between the last unseen and the first seen sample at either end.
          const auto edge = [&](double in, double out) {
            for (int k = 0; k < kVisibilityBisections; ++k) {
              const double mid = 0.5 * (in + out);
              (seen({mid})[0] ? in : out) = mid;
            }
            return in;
          };
          const auto at = [&](int i) { return samples[static_cast<size_t>(i)]; };
          a = first > 0 ? edge(at(first), at(first - 1)) : at(first);
          b = last < kVisibilitySamples - 1 ? edge(at(last), at(last + 1)) : at(last);
        }
      }
      if (any) params = Linspace(a, b, o.points_per_line);
    }
  }
  // The random numbers of every laid point are drawn whether it is seen or not, so that one
  // point's visibility does not shift the noise of the others.
  const Eigen::Vector3d image_line = ImageOfGroundLine(c.K, g.pose, u, offset);
  const Eigen::Vector2d normal = image_line.head<2>().normalized();
  std::vector<std::optional<Eigen::Vector2d>> ideal;
  std::vector<Eigen::Vector2d> noise;
  for (double s : params) {
    const Eigen::Vector3d p = offset * w + s * u;
    std::optional<Eigen::Vector2d> pixel = Project(c.K, g.pose, PointOnGround(c, g, p.x(), p.y()));
    const bool outlier = rng.Uniform() < o.outlier_fraction;
    const double size = rng.Uniform(o.outlier_min_px, o.outlier_max_px);
    const double sign = rng.Uniform() < 0.5 ? -1.0 : 1.0;
    const double n1 = rng.Normal(), n2 = rng.Normal();
    if (pixel && outlier) *pixel += sign * size * normal;
    ideal.push_back(pixel);
    noise.emplace_back(o.sigma_px * n1, o.sigma_px * n2);
  }
  const auto raw = RawPixels(c.camera, ideal, 0.5);
  std::vector<Eigen::Vector2d> points;
  for (size_t i = 0; i < raw.size(); ++i) {
    if (!raw[i]) continue;
    const Eigen::Vector2d p = Quantize(c, *raw[i] + noise[i]);
    if (InImage(c.camera, p)) points.push_back(p);
  }
  return points;
}

std::optional<Eigen::Vector2d> ObserveVanishingPoint(const Context& c, const FrameGeometry& g,
                                                     const LineSet& set, Random& rng) {
  const ObservationOptions& o = c.scenario.observation;
  const double sigma = o.vanishing_point_sigma_px.value_or(o.sigma_px);
  const double n1 = rng.Normal(), n2 = rng.Normal();
  const Eigen::Vector3d v = VanishingPoint(c.K, g.pose, set.Direction());
  if (std::abs(v.z()) < 1e-12 * v.head<2>().norm()) return std::nullopt;
  // A vanishing point may lie far outside the image (the reader allows 1e6 px); this keeps it
  // within kVanishingPointWiden image sizes, where the distortion model still maps it back.
  const auto raw =
      RawPixels(c.camera, {Eigen::Vector2d(v.head<2>() / v.z())}, kVanishingPointWiden);
  if (!raw[0]) return std::nullopt;
  return Quantize(c, *raw[0] + sigma * Eigen::Vector2d(n1, n2));
}

// Ground points at (ahead of the camera, Y).
void ObserveGroundPoints(const Context& c, const FrameGeometry& g,
                         const std::vector<Eigen::Vector2d>& places, Random& rng, Frame* frame) {
  const double sigma = c.scenario.observation.sigma_px;
  std::vector<std::optional<Eigen::Vector2d>> ideal;
  std::vector<Eigen::Vector2d> ground, noise;
  for (const Eigen::Vector2d& place : places) {
    const Eigen::Vector2d xy(g.pose.translation.x() + place.x(), place.y());
    ground.push_back(xy);
    ideal.push_back(Project(c.K, g.pose, PointOnGround(c, g, xy.x(), xy.y())));
    const double n1 = rng.Normal(), n2 = rng.Normal();
    noise.emplace_back(sigma * n1, sigma * n2);
  }
  const auto raw = RawPixels(c.camera, ideal, 0.5);
  for (size_t i = 0; i < raw.size(); ++i) {
    if (!raw[i]) continue;
    const Eigen::Vector2d p = Quantize(c, *raw[i] + noise[i]);
    if (!InImage(c.camera, p)) continue;
    GroundPointObservation observation;
    observation.ground = ground[i];
    observation.pixel = p;
    frame->ground_points.push_back(observation);
  }
}

// ---- the checkerboard session ----------------------------------------------------------------

struct BoardPlacement {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // of the inner-corner grid, in G
  double rotation = 0.0;                             // rad, about Z
};

// The corners' ground positions in OpenCV's row-major order: corner (r, c) is at board
// coordinates (c sq, r sq, 0), i.e. origin + (c sq, -r sq) for the unrotated board.
std::vector<Eigen::Vector2d> BoardCorners(const CheckerboardOptions& b, const BoardPlacement& at) {
  const Eigen::Rotation2Dd rotation(at.rotation);
  const Eigen::Vector2d half((b.columns - 1) * b.square / 2.0, -(b.rows - 1) * b.square / 2.0);
  std::vector<Eigen::Vector2d> corners;
  for (int r = 0; r < b.rows; ++r) {
    for (int col = 0; col < b.columns; ++col) {
      const Eigen::Vector2d local(col * b.square, -r * b.square);
      corners.push_back(at.centre + rotation * (local - half));
    }
  }
  return corners;
}

// The raw corners when every one of them is in the image (with the margin).
std::optional<std::vector<Eigen::Vector2d>> SeeBoard(const Context& c, const GroundFromCamera& pose,
                                                     const CheckerboardOptions& b,
                                                     const BoardPlacement& at) {
  std::vector<std::optional<Eigen::Vector2d>> ideal;
  for (const Eigen::Vector2d& corner : BoardCorners(b, at)) {
    ideal.push_back(ProjectGroundPoint(c.K, pose, corner));
    if (!ideal.back()) return std::nullopt;
  }
  const auto raw = RawPixels(c.camera, ideal, 0.5);
  std::vector<Eigen::Vector2d> corners;
  for (const auto& p : raw) {
    if (!p || !InImage(c.camera, *p, b.margin_px)) return std::nullopt;
    corners.push_back(*p);
  }
  return corners;
}

Checkerboard SimulateCheckerboard(const Context& c, const GroundFromCamera& pose, Random& place,
                                  Random& noise) {
  const CheckerboardOptions& b = *c.scenario.checkerboard;
  const Eigen::Vector2d half((b.columns - 1) * b.square / 2.0, -(b.rows - 1) * b.square / 2.0);
  BoardPlacement reference;
  if (b.board_origin_on_ground) {
    reference.centre = *b.board_origin_on_ground + half;
    if (!SeeBoard(c, pose, b, reference)) {
      Fail("checkerboard.board_origin_on_ground",
           "the reference board is not entirely in the image (with margin_px " +
               FormatNumber(b.margin_px) + ")");
    }
  } else {
    // The nearest distance ahead at which the board, centred on the camera's Y, is in view.
    std::optional<double> nearest;
    for (double d = 0.05; d < 200.0 && !nearest; d *= 1.02) {
      BoardPlacement at;
      at.centre = Eigen::Vector2d(pose.translation.x() + d, pose.translation.y());
      if (SeeBoard(c, pose, b, at)) nearest = d;
    }
    if (!nearest) {
      Fail("checkerboard",
           "the board is never entirely in view ahead of the camera; give board_origin_on_ground");
    }
    reference.centre =
        Eigen::Vector2d(pose.translation.x() + 1.25 * *nearest, pose.translation.y());
    if (!SeeBoard(c, pose, b, reference)) {
      reference.centre.x() = pose.translation.x() + *nearest;
    }
  }
  std::vector<BoardPlacement> placements = {reference};
  for (int view = 1; view < b.views; ++view) {
    bool placed = false;
    for (int attempt = 0; attempt < kPlacementAttempts && !placed; ++attempt) {
      BoardPlacement at;
      at.centre = reference.centre + Eigen::Vector2d(place.Uniform(-b.max_shift_x, b.max_shift_x),
                                                     place.Uniform(-b.max_shift_y, b.max_shift_y));
      at.rotation = place.Uniform(-b.max_rotation_deg, b.max_rotation_deg) * kDegToRad;
      if (SeeBoard(c, pose, b, at)) {
        placements.push_back(at);
        placed = true;
      }
    }
    if (!placed) {
      Fail("checkerboard.max_shift", "could not place view " + std::to_string(view) +
                                         " entirely in the image in " +
                                         std::to_string(kPlacementAttempts) +
                                         " tries; make max_shift or max_rotation_deg smaller");
    }
  }
  Checkerboard board;
  board.columns = b.columns;
  board.rows = b.rows;
  board.square = b.square;
  board.reference_view = 0;
  board.board_origin_on_ground = reference.centre - half;
  if (b.board_origin_on_ground) board.board_origin_on_ground = *b.board_origin_on_ground;
  for (const BoardPlacement& at : placements) {
    std::vector<Eigen::Vector2d> corners = *SeeBoard(c, pose, b, at);
    for (Eigen::Vector2d& corner : corners) {
      const double n1 = noise.Normal(), n2 = noise.Normal();
      corner = Quantize(c, corner + b.sigma_px * Eigen::Vector2d(n1, n2));
    }
    board.views.push_back(std::move(corners));
  }
  return board;
}

std::string FrameId(int i) {
  char id[32];
  std::snprintf(id, sizeof(id), "%06d", i);
  return id;
}

}  // namespace

// ---- the simulation --------------------------------------------------------------------------

Simulation SimulateWithMotion(const Scenario& scenario) {
  scenario.Check();
  const ObservationOptions& o = scenario.observation;
  const DriveOptions& drive = scenario.drive;
  const bool vehicle_frame = drive.ground_frame == GroundFrame::kVehicle;

  Simulation sim;
  sim.road = RoadProfile::Make(scenario.road, StreamSeed(scenario.seed, kRoadStream));
  const Context c{scenario, scenario.camera, scenario.camera.K(), sim.road};

  Random offset_rng(StreamSeed(scenario.seed, kOffsetStream));
  std::vector<LineSet> true_sets = scenario.line_sets;
  for (LineSet& set : true_sets) {
    for (double& offset : set.offsets) offset += set.offset_sigma * offset_rng.Normal();
    sim.true_offsets.push_back(set.offsets);
  }

  Dataset& dataset = sim.dataset;
  dataset.camera = scenario.camera;
  dataset.line_sets = scenario.line_sets;

  const std::vector<std::vector<int>> observed = ObservedLines(scenario);
  const bool vanishing_point = o.situation != Situation::kE &&
                               o.vanishing_point.value_or(DefaultVanishingPoint(o.situation));
  const bool lateral_known = o.lateral_known.value_or(DefaultLateralKnown(o.situation));
  std::vector<Eigen::Vector2d> ground_places;
  if (o.situation == Situation::kE) {
    for (double y : RectangleY(scenario)) {
      for (double ahead : o.rectangle_ahead) ground_places.emplace_back(ahead, y);
    }
  }
  ground_places.insert(ground_places.end(), o.markers.begin(), o.markers.end());

  Random rng(StreamSeed(scenario.seed, kFrameStream));
  const Wander& lateral = drive.lateral_wander;
  const Wander& heading = drive.heading_wander;
  for (int i = 0; i < drive.frames; ++i) {
    const double time = i / drive.fps;
    const double s = drive.speed * time;
    const double lateral_phase = 2.0 * kPi * s / lateral.wavelength + lateral.phase_deg * kDegToRad;
    const double y = lateral.amplitude * std::sin(lateral_phase);
    const double dy_ds =
        lateral.amplitude * 2.0 * kPi / lateral.wavelength * std::cos(lateral_phase);
    const double heading_deg = std::atan(dy_ds) * kRadToDeg +
                               heading.amplitude * std::sin(2.0 * kPi * s / heading.wavelength +
                                                            heading.phase_deg * kDegToRad);
    FrameMotion motion =
        VehicleOnRoad(sim.road, scenario.vehicle, drive.start_x + s, y, heading_deg);
    GroundFromCamera camera = CameraInRoadFrame(scenario.mount, scenario.vehicle, motion);

    // The dataset's G: in the vehicle mode its X origin follows the camera.
    if (i == 0) dataset.camera_x = vehicle_frame ? scenario.mount.x : camera.translation.x();
    if (vehicle_frame) {
      motion.ground_origin_x = camera.translation.x() - dataset.camera_x;
      camera.translation.x() = dataset.camera_x;
    }
    sim.motion.push_back(motion);

    Frame frame;
    frame.id = FrameId(i);
    frame.time = time;
    frame.truth = camera.ToPose(/*with_x=*/true);
    FrameGeometry g;
    g.pose = GroundFromCamera::FromPose(*frame.truth, dataset.camera_x);
    g.ground_origin_x = motion.ground_origin_x;

    for (size_t k = 0; k < true_sets.size(); ++k) {
      const LineSet& set = true_sets[k];
      if (observed[k].empty()) continue;
      std::optional<Eigen::Vector2d> vp;
      if (vanishing_point) {
        vp = ObserveVanishingPoint(c, g, set, rng);
        if (vp) frame.vanishing_points.push_back({set.name, *vp});
      }
      const size_t min_points = vp ? 1 : 2;
      for (int index : observed[k]) {
        std::vector<Eigen::Vector2d> points =
            ObserveLine(c, g, set, set.offsets[static_cast<size_t>(index)], rng);
        if (points.size() < min_points) continue;
        LineObservation line;
        line.set = set.name;
        line.index = index;
        line.points = std::move(points);
        frame.lines.push_back(std::move(line));
      }
    }
    ObserveGroundPoints(c, g, ground_places, rng, &frame);
    if (lateral_known) {
      frame.lateral = frame.truth->lateral + o.lateral_sigma * rng.Normal();
    }
    dataset.frames.push_back(std::move(frame));
  }

  if (scenario.checkerboard) {
    // At rest, level on flat ground, rear axle at (start_x, 0).
    const FrameMotion rest =
        VehicleOnRoad(RoadProfile(), scenario.vehicle, drive.start_x, 0.0, 0.0);
    GroundFromCamera camera = CameraInRoadFrame(scenario.mount, scenario.vehicle, rest);
    if (vehicle_frame) camera.translation.x() = dataset.camera_x;
    const GroundFromCamera pose = GroundFromCamera::FromPose(camera.ToPose(true), dataset.camera_x);
    Random place(StreamSeed(scenario.seed, kBoardPlacementStream));
    Random noise(StreamSeed(scenario.seed, kBoardNoiseStream));
    dataset.checkerboard = SimulateCheckerboard(c, pose, place, noise);
  }
  return sim;
}

Dataset Simulate(const Scenario& scenario) { return SimulateWithMotion(scenario).dataset; }

}  // namespace groundcal
