// The edits of the structure-aware dataset mutator (dataset_edits.h).
#include "dataset_edits.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "solve_config.h"

namespace groundcal::fuzz {
namespace {

// ---- numbers ---------------------------------------------------------------------------------

constexpr double kMax = std::numeric_limits<double>::max();
// clang-format off
constexpr double kExtremes[] = {
    0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, -1e-300,
    4.9406564584124654e-324, 2.2250738585072014e-308, 1e-12, 1e-9, 1e-6, 1e6, 1e9,
    1e15, 1e300, -1e300, kMax, -kMax, 2147483647.0, -2147483648.0,
    90.0, -90.0, 180.0, 360.0,
};
// clang-format on
constexpr std::int64_t kIntExtremes[] = {
    0, 1, -1, 2, 3, 4, 100000, 2147483647, -2147483648, 2147483648LL, 65536, 46341};

void CollectNumbers(Json& node, std::vector<Json*>* out) {
  if (node.is_number()) {
    out->push_back(&node);
  } else if (node.is_array() || node.is_object()) {
    for (Json& child : node) CollectNumbers(child, out);
  }
}

// Every number of the parts that the solvers read (not format and version).
std::vector<Json*> Numbers(Json& doc) {
  std::vector<Json*> numbers;
  for (const char* key : {"camera", "camera_position", "line_sets", "frames"}) {
    if (doc.contains(key)) CollectNumbers(doc[key], &numbers);
  }
  return numbers;
}

double Extreme(Rng& rng) { return kExtremes[Pick(rng, std::size(kExtremes))]; }

void SetExtreme(Rng& rng, Json* number) {
  if (number->is_number_integer() && !Chance(rng, 4)) {
    *number = kIntExtremes[Pick(rng, std::size(kIntExtremes))];
  } else {
    *number = Extreme(rng);
  }
}

// A small or large change of a number that keeps it finite.
void Nudge(Rng& rng, Json* number) {
  if (number->is_number_integer()) {
    const std::int64_t v = number->get<std::int64_t>();
    const std::int64_t deltas[] = {-1, 1, -v, v, 1000};
    *number = v + deltas[Pick(rng, std::size(deltas))];
    return;
  }
  const double v = number->get<double>();
  switch (Pick(rng, 8)) {
    case 0:
      *number = v * (1.0 + 1e-12);
      break;
    case 1:
      *number = v + 1e-12;
      break;
    case 2:
      *number = -v;
      break;
    case 3:
      *number = v * 2.0;
      break;
    case 4:
      *number = v * 1e-6;
      break;
    case 5:
      *number = std::nextafter(v, std::numeric_limits<double>::infinity());
      break;
    case 6:
      *number = std::round(v);
      break;
    default:
      *number = v + Uniform(rng, -10.0, 10.0);
      break;
  }
  if (!std::isfinite(number->get<double>())) *number = v;
}

// ---- dataset parts ---------------------------------------------------------------------------

bool IsPair(const Json& p) {
  return p.is_array() && p.size() == 2 && p[0].is_number() && p[1].is_number();
}

struct Pixel {
  double i = 0.0, j = 0.0;
};
Pixel At(const Json& p) { return {p[0].get<double>(), p[1].get<double>()}; }
Json PairOf(double i, double j) { return Json::array({i, j}); }

}  // namespace

Json* Frames(Json& doc) {
  return doc.contains("frames") && doc["frames"].is_array() && !doc["frames"].empty()
             ? &doc["frames"]
             : nullptr;
}
Json* Lines(Json& frame) {
  return frame.is_object() && frame.contains("lines") && frame["lines"].is_array() &&
                 !frame["lines"].empty()
             ? &frame["lines"]
             : nullptr;
}
Json* Points(Json& line) {
  if (!line.is_object() || !line.contains("points") || !line["points"].is_array()) return nullptr;
  Json& points = line["points"];
  for (const Json& p : points) {
    if (!IsPair(p)) return nullptr;
  }
  return points.empty() ? nullptr : &points;
}

namespace {

Json* RandomFrame(Rng& rng, Json& doc) {
  Json* frames = Frames(doc);
  return frames != nullptr ? &(*frames)[Pick(rng, frames->size())] : nullptr;
}
Json* RandomLine(Rng& rng, Json& doc) {
  Json* frame = RandomFrame(rng, doc);
  Json* lines = frame != nullptr ? Lines(*frame) : nullptr;
  return lines != nullptr ? &(*lines)[Pick(rng, lines->size())] : nullptr;
}

double ImageSize(Json& doc, const char* key, double fallback) {
  if (doc.contains("camera") && doc["camera"].is_object() && doc["camera"].contains(key) &&
      doc["camera"][key].is_number()) {
    return doc["camera"][key].get<double>();
  }
  return fallback;
}

// The image line through the first and last points of a line, as (a, b, c): a i + b j + c = 0.
bool LineThrough(const Json& points, double abc[3]) {
  const Pixel p = At(points.front()), q = At(points.back());
  abc[0] = p.j - q.j;
  abc[1] = q.i - p.i;
  abc[2] = p.i * q.j - q.i * p.j;
  return abc[0] != 0.0 || abc[1] != 0.0;
}

// Where the first two usable lines of a frame meet (their vanishing point), if they do.
bool VanishingPoint(Json& frame, Pixel* vp) {
  Json* lines = Lines(frame);
  if (lines == nullptr) return false;
  std::vector<std::array<double, 3>> found;
  for (Json& line : *lines) {
    Json* points = Points(line);
    std::array<double, 3> abc;
    if (points != nullptr && points->size() >= 2 && LineThrough(*points, abc.data())) {
      found.push_back(abc);
    }
    if (found.size() == 2) break;
  }
  if (found.size() < 2) return false;
  const auto& l = found[0];
  const auto& m = found[1];
  const double w = l[0] * m[1] - l[1] * m[0];
  if (w == 0.0) return false;
  vp->i = (l[1] * m[2] - l[2] * m[1]) / w;
  vp->j = (l[2] * m[0] - l[0] * m[2]) / w;
  return std::isfinite(vp->i) && std::isfinite(vp->j);
}

}  // namespace

// ---- the edits -------------------------------------------------------------------------------

// Many or few points on a line: new points between its first and last (on the line, with a
// little noise), or the line cut to one or two points.
bool PointCount(Rng& rng, Json& doc, std::size_t max_size) {
  Json* line = RandomLine(rng, doc);
  Json* points = line != nullptr ? Points(*line) : nullptr;
  if (points == nullptr) return false;
  if (Chance(rng, 3)) {
    const std::size_t keep = std::min<std::size_t>(points->size(), Chance(rng, 2) ? 1 : 2);
    points->erase(points->begin() + static_cast<std::ptrdiff_t>(keep), points->end());
    return true;
  }
  const std::size_t counts[] = {3, 10, 100, 1000, 3000, 10000};
  std::size_t n = counts[Pick(rng, std::size(counts))];
  n = std::min(n, max_size / 24);  // ~24 bytes a point
  const Pixel a = At(points->front()), b = At(points->back());
  const double noise = Chance(rng, 2) ? 0.0 : Uniform(rng, 0.0, 2.0);
  Json grown = Json::array();
  for (std::size_t k = 0; k < n; ++k) {
    const double t = n == 1 ? 0.0 : static_cast<double>(k) / static_cast<double>(n - 1);
    grown.push_back(PairOf(a.i + t * (b.i - a.i) + Uniform(rng, -noise, noise),
                           a.j + t * (b.j - a.j) + Uniform(rng, -noise, noise)));
  }
  *points = std::move(grown);
  return true;
}

// Coincident points: every point of a line (or of a whole frame) at one pixel, or one line's
// points copied onto another line.
bool Coincident(Rng& rng, Json& doc) {
  Json* frame = RandomFrame(rng, doc);
  Json* lines = frame != nullptr ? Lines(*frame) : nullptr;
  if (lines == nullptr) return false;
  Json* first = Points((*lines)[Pick(rng, lines->size())]);
  if (first == nullptr) return false;
  const Json point = (*first)[Pick(rng, first->size())];
  switch (Pick(rng, 3)) {
    case 0:  // one line
      for (Json& p : *first) p = point;
      break;
    case 1:  // the whole frame
      for (Json& line : *lines) {
        if (Json* points = Points(line)) {
          for (Json& p : *points) p = point;
        }
      }
      break;
    default: {  // two lines the same
      Json* other = Points((*lines)[Pick(rng, lines->size())]);
      if (other == nullptr) return false;
      *other = *first;
    }
  }
  return true;
}

// A line (or every line of a frame) squeezed towards the frame's vanishing point: its image
// shrinks to a point at the horizon. Or a line moved onto the horizontal through the vanishing
// point.
bool Horizon(Rng& rng, Json& doc) {
  Json* frame = RandomFrame(rng, doc);
  Pixel vp;
  if (frame == nullptr || !VanishingPoint(*frame, &vp)) return false;
  Json* lines = Lines(*frame);
  const double scales[] = {1e-1, 1e-3, 1e-6, 1e-9, 0.0};
  const double t = scales[Pick(rng, std::size(scales))];
  const bool all = Chance(rng, 2);
  const bool flat = Chance(rng, 4);
  const std::size_t only = Pick(rng, lines->size());
  for (std::size_t k = 0; k < lines->size(); ++k) {
    if (!all && k != only) continue;
    Json* points = Points((*lines)[k]);
    if (points == nullptr) continue;
    for (Json& p : *points) {
      const Pixel q = At(p);
      p = flat ? PairOf(q.i, vp.j) : PairOf(vp.i + t * (q.i - vp.i), vp.j + t * (q.j - vp.j));
    }
  }
  return true;
}

// Every line of a frame (and its ground points) outside the image but within the one image
// size the reader allows: shifted by the image size, or mirrored to negative pixels.
bool OutsideImage(Rng& rng, Json& doc) {
  Json* frame = RandomFrame(rng, doc);
  Json* lines = frame != nullptr ? Lines(*frame) : nullptr;
  if (lines == nullptr) return false;
  const double width = ImageSize(doc, "width", 640), height = ImageSize(doc, "height", 480);
  const int how = static_cast<int>(Pick(rng, 4));
  auto move = [&](Json& p) {
    const Pixel q = At(p);
    switch (how) {
      case 0:
        p = PairOf(q.i + width, q.j);
        break;
      case 1:
        p = PairOf(q.i, q.j + height);
        break;
      case 2:
        p = PairOf(-std::fmod(std::fabs(q.i), width) - 0.5, q.j);
        break;
      default:
        p = PairOf(q.i, -std::fmod(std::fabs(q.j), height) - 0.5);
        break;
    }
  };
  for (Json& line : *lines) {
    if (Json* points = Points(line)) {
      for (Json& p : *points) move(p);
    }
  }
  if (frame->contains("ground_points") && (*frame)["ground_points"].is_array()) {
    for (Json& g : (*frame)["ground_points"]) {
      if (g.is_object() && g.contains("pixel") && IsPair(g["pixel"])) move(g["pixel"]);
    }
  }
  return true;
}

// Frames: one duplicated (with a new id, next to the original so that times stay in order) or
// removed; lines: one duplicated (the same or another index of its set), removed, or two lines'
// indices swapped.
bool FramesAndLines(Rng& rng, Json& doc) {
  Json* frames = Frames(doc);
  if (frames == nullptr) return false;
  const std::size_t f = Pick(rng, frames->size());
  switch (Pick(rng, 5)) {
    case 0: {
      Json copy = (*frames)[f];
      if (copy.is_object()) copy["id"] = "dup" + std::to_string(rng() % 100000);
      frames->insert(frames->begin() + static_cast<std::ptrdiff_t>(f) + 1, std::move(copy));
      return true;
    }
    case 1:
      if (frames->size() < 2) return false;
      frames->erase(frames->begin() + static_cast<std::ptrdiff_t>(f));
      return true;
    default:
      break;
  }
  Json* lines = Lines((*frames)[f]);
  if (lines == nullptr) return false;
  const std::size_t l = Pick(rng, lines->size());
  switch (Pick(rng, 3)) {
    case 0: {
      Json copy = (*lines)[l];
      if (copy.is_object() && copy.contains("index") && copy["index"].is_number_integer() &&
          !Chance(rng, 4)) {
        copy["index"] = copy["index"].get<std::int64_t>() + (Chance(rng, 2) ? 1 : -1);
      }
      lines->push_back(std::move(copy));
      return true;
    }
    case 1:
      if (lines->size() < 2) return false;
      lines->erase(lines->begin() + static_cast<std::ptrdiff_t>(l));
      return true;
    default: {
      const std::size_t m = Pick(rng, lines->size());
      Json& a = (*lines)[l];
      Json& b = (*lines)[m];
      if (!a.is_object() || !b.is_object() || !a.contains("index") || !b.contains("index")) {
        return false;
      }
      std::swap(a["index"], b["index"]);
      return true;
    }
  }
}

// Intrinsics at their extremes: tiny or huge focal lengths, unequal fx and fy, the principal
// point far outside, tiny or huge images, strong or tiny distortion, another coefficient count.
bool Intrinsics(Rng& rng, Json& doc) {
  if (!doc.contains("camera") || !doc["camera"].is_object()) return false;
  Json& camera = doc["camera"];
  const double focal[] = {1e-6, 1e-3, 1.0, 10.0, 1e5, 1e9};
  const double centre[] = {0.0, -1e6, 1e6, -0.5, 1e-300};
  const double coefficient[] = {1e-300, 1e-6, 0.5, -0.5, 2.0, -3.0, 1e3, -1e3};
  switch (Pick(rng, 6)) {
    case 0:
      camera[Chance(rng, 2) ? "fx" : "fy"] = focal[Pick(rng, std::size(focal))];
      break;
    case 1: {
      const double f = focal[Pick(rng, std::size(focal))];
      camera["fx"] = f;
      camera["fy"] = f;
      break;
    }
    case 2:
      camera[Chance(rng, 2) ? "cx" : "cy"] = centre[Pick(rng, std::size(centre))];
      break;
    case 3: {
      const std::int64_t sizes[] = {1, 2, 3, 100000, 2147483647};
      camera[Chance(rng, 2) ? "width" : "height"] = sizes[Pick(rng, std::size(sizes))];
      break;
    }
    case 4: {
      const std::size_t counts[] = {0, 4, 5, 8, 12, 14};
      Json d = Json::array();
      const std::size_t n = counts[Pick(rng, std::size(counts))];
      for (std::size_t k = 0; k < n; ++k) d.push_back(0.0);
      if (n > 0) d[Pick(rng, n)] = coefficient[Pick(rng, std::size(coefficient))];
      camera["distortion"] = std::move(d);
      break;
    }
    default:
      if (!camera.contains("distortion") || !camera["distortion"].is_array() ||
          camera["distortion"].empty()) {
        return false;
      }
      camera["distortion"][Pick(rng, camera["distortion"].size())] =
          coefficient[Pick(rng, std::size(coefficient))];
  }
  return true;
}

// Line sets: a direction at an extreme, two offsets nearly equal, huge offsets, a huge sigma,
// line groups good and bad.
bool LineSets(Rng& rng, Json& doc) {
  if (!doc.contains("line_sets") || !doc["line_sets"].is_array() || doc["line_sets"].empty()) {
    return false;
  }
  Json& set = doc["line_sets"][Pick(rng, doc["line_sets"].size())];
  if (!set.is_object()) return false;
  switch (Pick(rng, 4)) {
    case 0: {
      const double directions[] = {90.0, -90.0, 45.0, 1e-12, 180.0, 360.0, 1e10, 89.999999};
      set["direction_deg"] = directions[Pick(rng, std::size(directions))];
      return true;
    }
    case 1:
    case 2: {
      if (!set.contains("offsets") || !set["offsets"].is_array() || set["offsets"].size() < 2) {
        return false;
      }
      Json& offsets = set["offsets"];
      const std::size_t a = Pick(rng, offsets.size());
      const std::size_t b = (a + 1) % offsets.size();
      if (!offsets[a].is_number()) return false;
      const double gaps[] = {1e-12, 1e-9, 1e-6, 1e-3};
      if (Chance(rng, 2)) {
        offsets[b] = offsets[a].get<double>() + gaps[Pick(rng, std::size(gaps))];
      } else {
        const double scale[] = {1e-6, 1e3, 1e6, 1e12};
        const double s = scale[Pick(rng, std::size(scale))];
        for (Json& o : offsets) {
          if (o.is_number()) o = o.get<double>() * s;
        }
      }
      return true;
    }
    default: {
      const double sigmas[] = {0.0, 1e-12, 1.0, 1e6, 1e300};
      set["offset_sigma"] = sigmas[Pick(rng, std::size(sigmas))];
      if (Chance(rng, 2)) {
        // Line groups: a marking's lines, or indices out of the set, repeated, or one alone.
        const int n = set.contains("offsets") && set["offsets"].is_array()
                          ? static_cast<int>(set["offsets"].size())
                          : 2;
        const int groups[][2] = {{0, 1}, {0, n}, {1, 1}, {-1, 0}, {n - 1, 0}};
        const auto& g = groups[Pick(rng, std::size(groups))];
        set["offset_groups"] = Chance(rng, 4) ? Json::array({Json::array({g[0]})})
                                              : Json::array({Json::array({g[0], g[1]})});
      }
      return true;
    }
  }
}

// A vanishing point for the first line's set (where the frame's lines meet, or far away), or
// none; a known lateral or none.
bool VanishingPointsAndLateral(Rng& rng, Json& doc) {
  Json* frame = RandomFrame(rng, doc);
  if (frame == nullptr || !frame->is_object()) return false;
  if (Chance(rng, 3)) {
    if (frame->contains("lateral") && Chance(rng, 2)) {
      frame->erase("lateral");
    } else {
      const double laterals[] = {0.0, 0.3, -5.0, 1e6, 1e-12};
      (*frame)["lateral"] = laterals[Pick(rng, std::size(laterals))];
    }
    return true;
  }
  if (frame->contains("vanishing_points") && Chance(rng, 2)) {
    frame->erase("vanishing_points");
    return true;
  }
  Json* lines = Lines(*frame);
  if (lines == nullptr || !(*lines)[0].is_object() || !(*lines)[0].contains("set")) return false;
  Pixel vp;
  if (!VanishingPoint(*frame, &vp) || Chance(rng, 3)) {
    const double far[] = {-1e6, 1e6, 0.0, 999999.0};
    vp = {far[Pick(rng, std::size(far))], far[Pick(rng, std::size(far))]};
  }
  (*frame)["vanishing_points"] =
      Json::array({Json{{"set", (*lines)[0]["set"]}, {"point", PairOf(vp.i, vp.j)}}});
  return true;
}

// Ground points: six laid out as the double rectangle of situation e (pixels taken from the
// frame's line points), all at one pixel, or none.
bool GroundPoints(Rng& rng, Json& doc) {
  Json* frame = RandomFrame(rng, doc);
  if (frame == nullptr || !frame->is_object()) return false;
  if (frame->contains("ground_points") && Chance(rng, 3)) {
    frame->erase("ground_points");
    return true;
  }
  std::vector<Json> pixels;
  if (Json* lines = Lines(*frame)) {
    for (Json& line : *lines) {
      if (Json* points = Points(line)) {
        for (const Json& p : *points) pixels.push_back(p);
      }
    }
  }
  if (pixels.empty()) pixels.push_back(PairOf(320.0, 400.0));
  Json points = Json::array();
  const bool same = Chance(rng, 4);
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 2; ++col) {
      points.push_back(Json{{"ground", PairOf(3.0 + 3.0 * col, 1.22 * (row - 1))},
                            {"pixel", same ? pixels[0] : pixels[Pick(rng, pixels.size())]}});
    }
  }
  (*frame)["ground_points"] = std::move(points);
  return true;
}

// Times: every frame timed with equal, tiny or huge steps, or no times at all.
bool Times(Rng& rng, Json& doc) {
  Json* frames = Frames(doc);
  if (frames == nullptr) return false;
  const double steps[] = {0.0, 1e-12, 1.0 / 30.0, 1.0, 1e6};
  const double step = steps[Pick(rng, std::size(steps))];
  const bool remove = Chance(rng, 4);
  double t = Chance(rng, 2) ? 0.0 : 1e9;
  for (Json& frame : *frames) {
    if (!frame.is_object()) continue;
    if (remove) {
      frame.erase("time");
    } else {
      frame["time"] = t;
      t += step;
    }
  }
  return true;
}

// Noise of some size on every point of a line.
bool Noise(Rng& rng, Json& doc) {
  Json* line = RandomLine(rng, doc);
  Json* points = line != nullptr ? Points(*line) : nullptr;
  if (points == nullptr) return false;
  const double sizes[] = {1e-9, 1e-3, 1.0, 30.0};
  const double s = sizes[Pick(rng, std::size(sizes))];
  for (Json& p : *points) {
    const Pixel q = At(p);
    p = PairOf(q.i + Uniform(rng, -s, s), q.j + Uniform(rng, -s, s));
  }
  return true;
}

bool Config(Rng& rng, Json& doc) {
  doc["x-fuzz-config"] = static_cast<unsigned>(rng() & groundcal::fuzz::kAllBits);
  return true;
}

// The rest: any number at an extreme or nudged; the truth or the checkerboard removed (the
// solvers do not read them); camera_position.x far away.
bool Other(Rng& rng, Json& doc) {
  switch (Pick(rng, 4)) {
    case 0:
    case 1: {
      std::vector<Json*> numbers = Numbers(doc);
      if (numbers.empty()) return false;
      Json* n = numbers[Pick(rng, numbers.size())];
      if (Chance(rng, 2))
        SetExtreme(rng, n);
      else
        Nudge(rng, n);
      return true;
    }
    case 2: {
      Json* frame = RandomFrame(rng, doc);
      if (frame != nullptr && frame->is_object() && frame->contains("truth")) {
        frame->erase("truth");
        return true;
      }
      if (doc.contains("checkerboard")) {
        doc.erase("checkerboard");
        return true;
      }
      return false;
    }
    default:
      doc["camera_position"] = Json{{"x", Extreme(rng)}};
      return true;
  }
}

}  // namespace groundcal::fuzz
