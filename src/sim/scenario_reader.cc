// The strict reader of the scenario JSON (datasets/README.md, key by key): the keys into the
// options structs of simulator.h, then Scenario::Check.
#include <Eigen/Core>
#include <cstddef>
#include <fstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "appearance.h"
#include "groundcal/closed_form.h"
#include "groundcal/enum_names.h"
#include "groundcal/error.h"
#include "groundcal/road.h"
#include "groundcal/simulator.h"
#include "json_reader.h"

namespace groundcal {
namespace {

using internal::Json;
using internal::JsonCursor;
using internal::ObjectReader;

constexpr const char* kScenarioFormat = "groundcal-scenario";
constexpr int kScenarioVersion = 1;

// ---- the names of the enums in the file ------------------------------------------------------

constexpr EnumName<RoadType> kRoadTypeNames[] = {{RoadType::kFlat, "flat"},
                                                 {RoadType::kSinusoids, "sinusoids"},
                                                 {RoadType::kIso8608, "iso8608"}};
constexpr EnumName<TrackSelection> kTrackNames[] = {{TrackSelection::kBoth, "both"},
                                                    {TrackSelection::kLeft, "left"},
                                                    {TrackSelection::kRight, "right"}};
constexpr EnumName<GroundFrame> kGroundFrameNames[] = {{GroundFrame::kVehicle, "vehicle"},
                                                       {GroundFrame::kRoad, "road"}};
constexpr EnumName<PointSpacing> kSpacingNames[] = {{PointSpacing::kRange, "range"},
                                                    {PointSpacing::kVisible, "visible"}};
// The situations as SituationName spells them, without "auto" (a scenario names its situation).
constexpr EnumName<Situation> kSituationNames[] = {{Situation::kA, "a"},
                                                   {Situation::kB, "b"},
                                                   {Situation::kC, "c"},
                                                   {Situation::kD, "d"},
                                                   {Situation::kE, "e"}};

// The value that a string of the file names; fails as the other JSON readers do:
// `expected one of "vehicle", "road", got string "world"`.
template <typename E, std::size_t N>
E ReadEnum(const JsonCursor& cursor, const EnumName<E> (&table)[N]) {
  const std::string value = cursor.AsString();
  std::string known;
  for (const EnumName<E>& entry : table) {
    if (value == entry.name) return entry.value;
    known += (known.empty() ? "\"" : ", \"") + std::string(entry.name) + "\"";
  }
  cursor.Fail("expected one of " + known + ", got " + internal::DescribeJson(cursor.json()));
}

// ---- the parts of a scenario -----------------------------------------------------------------

std::pair<double, double> ReadPair(const JsonCursor& cursor) {
  const std::vector<double> values = cursor.AsNumbers(2, 2);
  return {values[0], values[1]};
}

Eigen::Vector2d ReadPoint(const JsonCursor& cursor) {
  const auto [x, y] = ReadPair(cursor);
  return Eigen::Vector2d(x, y);
}

Wander ReadWander(ObjectReader object, const std::string& amplitude_key) {
  Wander wander;
  wander.amplitude = object.NumberOr(amplitude_key, wander.amplitude);
  wander.wavelength = object.NumberOr("wavelength", wander.wavelength);
  wander.phase_deg = object.NumberOr("phase_deg", wander.phase_deg);
  object.Finish();
  return wander;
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

MountChange ReadMountChange(ObjectReader change) {
  MountChange c;
  c.time = change.Required("time").AsNumber();
  c.yaw = change.NumberOr("yaw", c.yaw);
  c.pitch = change.NumberOr("pitch", c.pitch);
  c.roll = change.NumberOr("roll", c.roll);
  c.height = change.NumberOr("height", c.height);
  c.lateral = change.NumberOr("lateral", c.lateral);
  change.Finish();
  return c;
}

VehicleOptions ReadVehicle(ObjectReader vehicle) {
  VehicleOptions v;
  v.wheelbase = vehicle.NumberOr("wheelbase", v.wheelbase);
  v.track = vehicle.NumberOr("track", v.track);
  vehicle.Finish();
  return v;
}

Sinusoid ReadSinusoid(ObjectReader object) {
  Sinusoid sinusoid;
  sinusoid.amplitude = object.Required("amplitude").AsNumber();
  sinusoid.wavelength = object.Required("wavelength").AsNumber();
  sinusoid.phase_deg = object.NumberOr("phase_deg", sinusoid.phase_deg);
  if (const auto track = object.Optional("track")) sinusoid.track = ReadEnum(*track, kTrackNames);
  object.Finish();
  return sinusoid;
}

// The road, and the scenario's lines_on_profile that the file keeps with it.
void ReadRoad(ObjectReader road, Scenario* s) {
  RoadOptions& r = s->road;
  if (const auto type = road.Optional("type")) r.type = ReadEnum(*type, kRoadTypeNames);
  if (const auto v = road.OptionalBool("lines_on_profile")) s->lines_on_profile = *v;
  // Keys of another road type are refused with a message that says so.
  const auto only_with = [&](const char* key, RoadType type) {
    if (r.type != type && road.Has(key)) {
      road.FailAt(key, std::string("only with \"type\": \"") + NameOf(kRoadTypeNames, type) + "\"");
    }
  };
  only_with("sinusoids", RoadType::kSinusoids);
  for (const char* key : {"class", "band", "length"}) only_with(key, RoadType::kIso8608);
  if (r.type == RoadType::kSinusoids) {
    for (const JsonCursor& item : road.Required("sinusoids").AsArray(1)) {
      r.sinusoids.push_back(ReadSinusoid(ObjectReader(item)));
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
    d.ground_frame = ReadEnum(*frame, kGroundFrameNames);
  }
  if (const auto w = drive.Optional("lateral_wander")) {
    d.lateral_wander = ReadWander(ObjectReader(*w), "amplitude");
  }
  if (const auto w = drive.Optional("heading_wander")) {
    d.heading_wander = ReadWander(ObjectReader(*w), "amplitude_deg");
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
    o.situation = ReadEnum(*situation, kSituationNames);
  }
  if (const auto n = observation.Optional("points_per_line")) o.points_per_line = n->AsInt();
  if (const auto range = observation.Optional("range")) {
    std::tie(o.range_near, o.range_far) = ReadPair(*range);
  }
  o.half_width = observation.NumberOr("half_width", o.half_width);
  if (const auto spacing = observation.Optional("spacing")) {
    o.spacing = ReadEnum(*spacing, kSpacingNames);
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
  Json document = internal::ParseJson(in, source);
  const internal::ScopedJsonRelease release(document);
  ObjectReader root(JsonCursor(document, source));
  internal::ReadFormatAndVersion(root, kScenarioFormat, kScenarioVersion);
  Scenario s;
  if (const auto name = root.OptionalString("name")) s.name = *name;
  if (const auto seed = root.Optional("seed")) s.seed = seed->AsUInt64();
  s.camera = ReadCamera(ObjectReader(root.Required("camera")));
  s.mount = ReadMount(ObjectReader(root.Required("mount")));
  if (const auto v = root.Optional("mount_change")) {
    s.mount_change = ReadMountChange(ObjectReader(*v));
  }
  if (const auto v = root.Optional("vehicle")) s.vehicle = ReadVehicle(ObjectReader(*v));
  if (const auto v = root.Optional("road")) ReadRoad(ObjectReader(*v), &s);
  if (const auto v = root.Optional("drive")) s.drive = ReadDrive(ObjectReader(*v));
  s.line_sets = ReadLineSets(root.Required("line_sets"));
  if (const auto v = root.Optional("observation")) {
    s.observation = ReadObservation(ObjectReader(*v));
  }
  if (const auto v = root.Optional("checkerboard")) {
    s.checkerboard = ReadCheckerboard(ObjectReader(*v));
  }
  if (const auto v = root.Optional("appearance")) {
    s.appearance = sim::ReadAppearance(ObjectReader(*v));
  }
  root.Finish();
  // The checks name the scenario key; the reader adds the source.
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

}  // namespace groundcal
