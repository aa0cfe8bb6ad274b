// The scenario's `appearance`: strict reader and checks (appearance.h).
#include "appearance.h"

#include <cmath>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "checks.h"
#include "groundcal/enum_names.h"
#include "groundcal/error.h"

namespace groundcal::sim {
namespace {

using internal::FormatNumber;
using internal::JsonCursor;
using internal::JsonPathIndex;
using internal::JsonPathKey;
using internal::ObjectReader;

constexpr EnumName<MarkingPaint> kPaintNames[] = {{MarkingPaint::kBright, "bright"},
                                                  {MarkingPaint::kDark, "dark"},
                                                  {MarkingPaint::kEdge, "edge"}};
constexpr EnumName<ImageFormat> kFormatNames[] = {{ImageFormat::kPng, "png"},
                                                  {ImageFormat::kJpeg, "jpg"}};

template <typename E, std::size_t N>
E ReadName(const JsonCursor& cursor, const EnumName<E> (&table)[N]) {
  const std::string value = cursor.AsString();
  std::string known;
  for (const EnumName<E>& entry : table) {
    if (value == entry.name) return entry.value;
    known += (known.empty() ? "\"" : ", \"") + std::string(entry.name) + "\"";
  }
  cursor.Fail("expected one of " + known + ", got " + internal::DescribeJson(cursor.json()));
}

// The keys of one marking, over `look` (the set's, for a line's entry).
void ReadMarkingKeys(ObjectReader* object, MarkingLook* look) {
  look->width = object->NumberOr("marking_width", look->width);
  if (const auto paint = object->Optional("marking")) look->paint = ReadName(*paint, kPaintNames);
  if (const auto grey = object->OptionalNumber("grey")) look->grey = *grey;
  if (const auto far = object->OptionalNumber("far_grey")) look->far_grey = *far;
  if (const auto dashed = object->OptionalBool("dashed")) look->dashed = *dashed;
  if (const auto dash = object->Optional("dash")) {
    const std::vector<double> v = dash->AsNumbers(2, 2);
    look->dash = v[0];
    look->gap = v[1];
  }
  look->dash_phase = object->NumberOr("dash_phase", look->dash_phase);
}

LineSetLook ReadLineSetLook(ObjectReader object) {
  LineSetLook set;
  ReadMarkingKeys(&object, &set.look);
  if (const auto lines = object.Optional("lines")) {
    for (const JsonCursor& item : lines->AsArray(1)) {
      ObjectReader line(item);
      MarkingLook look = set.look;
      ReadMarkingKeys(&line, &look);
      line.Finish();
      set.lines.push_back(look);
    }
  }
  object.Finish();
  return set;
}

BoardLook ReadBoard(ObjectReader object) {
  BoardLook b;
  if (const auto pattern = object.Optional("pattern")) {
    const std::vector<JsonCursor> n = pattern->AsArray(2, 2);
    b.columns = n[0].AsInt();
    b.rows = n[1].AsInt();
  }
  b.square = object.NumberOr("square", b.square);
  {
    const std::vector<double> origin = object.Required("origin").AsNumbers(2, 2);
    b.origin = Eigen::Vector2d(origin[0], origin[1]);
  }
  b.border = object.NumberOr("border", b.border);
  b.black = object.NumberOr("black", b.black);
  b.white = object.NumberOr("white", b.white);
  object.Finish();
  return b;
}

BoxLook ReadBox(ObjectReader object) {
  BoxLook b;
  const std::vector<double> x = object.Required("x").AsNumbers(2, 2);
  const std::vector<double> y = object.Required("y").AsNumbers(2, 2);
  b.x0 = x[0];
  b.x1 = x[1];
  b.y0 = y[0];
  b.y1 = y[1];
  b.height = object.Required("height").AsNumber();
  b.grey = object.NumberOr("grey", b.grey);
  object.Finish();
  return b;
}

void CheckGrey(const std::string& path, double grey) {
  if (!(std::isfinite(grey) && grey >= 0.0 && grey <= 255.0)) {
    Fail(path, "a grey level must be within [0, 255], got " + FormatNumber(grey));
  }
}

void CheckAtMost(const std::string& path, double value, double max) {
  CheckNonNegative(path, value);
  if (value > max)
    Fail(path, "must be at most " + FormatNumber(max) + ", got " + FormatNumber(value));
}

void CheckMarking(const std::string& path, const MarkingLook& look) {
  CheckPositive(JsonPathKey(path, "marking_width"), look.width);
  if (look.grey) CheckGrey(JsonPathKey(path, "grey"), *look.grey);
  if (look.paint == MarkingPaint::kEdge) {
    if (!look.far_grey) {
      Fail(JsonPathKey(path, "far_grey"),
           "missing: an edge needs the grey of the surface beyond it");
    }
    if (look.dashed) Fail(JsonPathKey(path, "dashed"), "an edge is not dashed");
  } else if (look.far_grey) {
    Fail(JsonPathKey(path, "far_grey"),
         "only an edge (\"marking\": \"edge\") has a surface beyond it");
  }
  if (look.far_grey) CheckGrey(JsonPathKey(path, "far_grey"), *look.far_grey);
  CheckPositive(JsonPathIndex(JsonPathKey(path, "dash"), 0), look.dash);
  CheckPositive(JsonPathIndex(JsonPathKey(path, "dash"), 1), look.gap);
  CheckFinite(JsonPathKey(path, "dash_phase"), look.dash_phase);
}

}  // namespace

Appearance ReadAppearance(ObjectReader object) {
  Appearance a;
  if (const auto format = object.Optional("format")) a.format = ReadName(*format, kFormatNames);
  if (const auto q = object.OptionalInt("jpeg_quality")) a.jpeg_quality = *q;
  if (const auto s = object.OptionalInt("supersampling")) a.supersampling = *s;
  a.ground_grey = object.NumberOr("ground_grey", a.ground_grey);
  a.texture_amplitude = object.NumberOr("texture_amplitude", a.texture_amplitude);
  a.texture_scale = object.NumberOr("texture_scale", a.texture_scale);
  a.sky_grey = object.NumberOr("sky_grey", a.sky_grey);
  a.bright_grey = object.NumberOr("bright_grey", a.bright_grey);
  a.dark_grey = object.NumberOr("dark_grey", a.dark_grey);
  a.blur_sigma = object.NumberOr("blur_sigma", a.blur_sigma);
  a.noise_sigma = object.NumberOr("noise_sigma", a.noise_sigma);
  if (const auto markings = object.Optional("markings")) {
    ObjectReader sets(*markings);
    for (const auto& item : markings->json().items()) {
      const std::string& name = item.key();
      if (name.rfind("x-", 0) == 0) continue;
      a.markings[name] = ReadLineSetLook(ObjectReader(sets.Required(name)));
    }
    sets.Finish();
  }
  if (const auto board = object.Optional("chessboard"))
    a.chessboard = ReadBoard(ObjectReader(*board));
  if (const auto curve = object.Optional("curve")) {
    ObjectReader c(*curve);
    CurveLook look;
    look.start = c.Required("start").AsNumber();
    look.curvature = c.Required("curvature").AsNumber();
    c.Finish();
    a.curve = look;
  }
  if (const auto obstacles = object.Optional("obstacles")) {
    for (const JsonCursor& item : obstacles->AsArray(1))
      a.obstacles.push_back(ReadBox(ObjectReader(item)));
  }
  object.Finish();
  return a;
}

void CheckAppearance(const Scenario& scenario) {
  const Appearance& a = *scenario.appearance;
  if (a.jpeg_quality < 1 || a.jpeg_quality > 100) {
    Fail("appearance.jpeg_quality",
         "must be within 1 .. 100, got " + std::to_string(a.jpeg_quality));
  }
  if (a.supersampling < 1 || a.supersampling > 16) {
    Fail("appearance.supersampling",
         "must be within 1 .. 16 (sub-pixels per side), got " + std::to_string(a.supersampling));
  }
  const double samples = static_cast<double>(scenario.camera.width) * scenario.camera.height *
                         a.supersampling * a.supersampling;
  if (samples > kMaxRenderSamples) {
    Fail("appearance.supersampling", "the camera's " + std::to_string(scenario.camera.width) +
                                         " x " + std::to_string(scenario.camera.height) +
                                         " pixels with " + std::to_string(a.supersampling) + " x " +
                                         std::to_string(a.supersampling) + " sub-pixels make " +
                                         FormatNumber(samples) + " rays, more than the " +
                                         FormatNumber(kMaxRenderSamples) + " a renderer holds");
  }
  CheckGrey("appearance.ground_grey", a.ground_grey);
  CheckAtMost("appearance.texture_amplitude", a.texture_amplitude, 255.0);
  CheckPositive("appearance.texture_scale", a.texture_scale);
  CheckGrey("appearance.sky_grey", a.sky_grey);
  CheckGrey("appearance.bright_grey", a.bright_grey);
  CheckGrey("appearance.dark_grey", a.dark_grey);
  CheckAtMost("appearance.blur_sigma", a.blur_sigma, 20.0);
  CheckAtMost("appearance.noise_sigma", a.noise_sigma, 100.0);
  for (const auto& [name, set] : a.markings) {
    const std::string path = JsonPathKey("appearance.markings", name);
    const LineSet* line_set = nullptr;
    for (const LineSet& s : scenario.line_sets) {
      if (s.name == name) line_set = &s;
    }
    if (line_set == nullptr) Fail(path, "names no line set of the scenario");
    if (set.look.paint == MarkingPaint::kEdge) {
      Fail(JsonPathKey(path, "marking"),
           "\"edge\" is a property of one line (in lines[]), not of a set, as in a target");
    }
    CheckMarking(path, set.look);
    if (!set.lines.empty() && set.lines.size() != line_set->offsets.size()) {
      Fail(JsonPathKey(path, "lines"), "needs one entry per offset of the set (" +
                                           std::to_string(line_set->offsets.size()) + "), got " +
                                           std::to_string(set.lines.size()));
    }
    for (std::size_t k = 0; k < set.lines.size(); ++k) {
      CheckMarking(JsonPathIndex(JsonPathKey(path, "lines"), k), set.lines[k]);
    }
  }
  if (a.chessboard) {
    const BoardLook& b = *a.chessboard;
    if (b.columns < 2 || b.rows < 2 || b.columns > 1000 || b.rows > 1000) {
      Fail("appearance.chessboard.pattern", "counts inner corners, each within 2 .. 1000, got [" +
                                                std::to_string(b.columns) + ", " +
                                                std::to_string(b.rows) + "]");
    }
    CheckPositive("appearance.chessboard.square", b.square);
    CheckFinite("appearance.chessboard.origin[0]", b.origin.x());
    CheckFinite("appearance.chessboard.origin[1]", b.origin.y());
    if (b.border >= 0.0) CheckFinite("appearance.chessboard.border", b.border);
    CheckGrey("appearance.chessboard.black", b.black);
    CheckGrey("appearance.chessboard.white", b.white);
  }
  for (std::size_t k = 0; k < a.obstacles.size(); ++k) {
    const BoxLook& b = a.obstacles[k];
    const std::string path = JsonPathIndex("appearance.obstacles", k);
    for (const auto& [key, lo, hi] : {std::tuple{"x", b.x0, b.x1}, std::tuple{"y", b.y0, b.y1}}) {
      const std::string range = JsonPathKey(path, key);
      CheckFinite(JsonPathIndex(range, 0), lo);
      CheckFinite(JsonPathIndex(range, 1), hi);
      if (!(lo < hi)) {
        Fail(range, "needs [from, to] with from < to, got [" + FormatNumber(lo) + ", " +
                        FormatNumber(hi) + "]");
      }
    }
    CheckPositive(JsonPathKey(path, "height"), b.height);
    CheckGrey(JsonPathKey(path, "grey"), b.grey);
  }
  if (a.curve) {
    const CurveLook& c = *a.curve;
    CheckFinite("appearance.curve.start", c.start);
    if (!(std::isfinite(c.curvature) && c.curvature != 0.0 && std::abs(c.curvature) <= 1.0)) {
      Fail("appearance.curve.curvature",
           "must be a finite number, not 0, within [-1, 1] 1/m, got " + FormatNumber(c.curvature));
    }
    const double radius = 1.0 / c.curvature;
    for (const LineSet& set : scenario.line_sets) {
      if (set.direction_deg != 0.0) {
        Fail("appearance.curve", "bends the lines of sets at direction 0 only; the set \"" +
                                     set.name + "\" is at " + FormatNumber(set.direction_deg) +
                                     " deg");
      }
      for (const double offset : set.offsets) {
        // Each line's radius, radius - offset, keeps the sign and at least 1 m.
        if (!((radius - offset) * (radius > 0.0 ? 1.0 : -1.0) >= 1.0)) {
          Fail("appearance.curve.curvature", "the radius " + FormatNumber(radius) +
                                                 " m leaves the line at offset " +
                                                 FormatNumber(offset) + " of the set \"" +
                                                 set.name + "\" less than 1 m from the centre");
        }
      }
    }
  }
  if (scenario.lines_on_profile) {
    Fail("appearance",
         "the renderer draws the flat ground Z = 0 of each frame; it cannot draw "
         "lines on the road's profile (road.lines_on_profile is true)");
  }
}

}  // namespace groundcal::sim
