// The renderer with exact truth (render.h): rays through the camera model, the ground plane of
// each frame, the markings, the chessboard and the texture fixed to the road; blur, noise and 8
// bits with OpenCV (imgproc, imgcodecs).
#include "groundcal/render.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "random_streams.h"

namespace groundcal {
namespace {

// A ray that reaches the ground farther than kMaxGroundDistance (dataset.h) shows the texture's
// mean: the lattice's integer coordinates stay small, and so far away the texture is finer than a
// sub-pixel anyway.
constexpr double kInf = std::numeric_limits<double>::infinity();

// One line to draw: its offset and look, the grey resolved.
struct LineToDraw {
  double offset = 0.0;
  double half_width = 0.0;
  float grey = 0.0f;
  bool dashed = false;
  double dash = 0.0, period = 0.0, phase = 0.0;
};

// One edge: the surface beyond `offset` on the side `side` (+1: increasing offsets) has `grey`.
struct EdgeToDraw {
  double offset = 0.0;
  double side = 1.0;
  float grey = 0.0f;
};

struct SetToDraw {
  Eigen::Vector2d along;   // u = (cos a, sin a)
  Eigen::Vector2d across;  // w = (-sin a, cos a): the offsets' axis
  std::vector<LineToDraw> lines;
  std::vector<EdgeToDraw> edges;
};

// A value in [-1, 1] for the lattice point (ix, iy) of the texture's octave `seed`.
double LatticeValue(std::uint64_t seed, std::int64_t ix, std::int64_t iy) {
  const std::uint64_t h =
      SplitMix64(seed ^ (static_cast<std::uint64_t>(ix) * 0x9E3779B97F4A7C15ull) ^
                 (static_cast<std::uint64_t>(iy) * 0xC2B2AE3D27D4EB4Full));
  return static_cast<double>(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

// Value noise at (x, y) in cells: bilinear between the lattice values with a smoothstep.
double ValueNoise(std::uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3.0 - 2.0 * tx);
  ty = ty * ty * (3.0 - 2.0 * ty);
  const double a = LatticeValue(seed, ix, iy), b = LatticeValue(seed, ix + 1, iy);
  const double c = LatticeValue(seed, ix, iy + 1), d = LatticeValue(seed, ix + 1, iy + 1);
  return (a + (b - a) * tx) * (1.0 - ty) + (c + (d - c) * tx) * ty;
}

// The distance along the ray o + lambda d (lambda > 0) at which it enters the box, or +inf when
// it misses it: the slabs of the three axes intersected (a ray parallel to a slab's planes
// stays in it or out of it).
double RayEntersBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const BoxLook& b) {
  const double lo[3] = {b.x0, b.y0, 0.0};
  const double hi[3] = {b.x1, b.y1, b.height};
  double enter = 0.0, leave = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      if (o[k] < lo[k] || o[k] > hi[k]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double t0 = (lo[k] - o[k]) / d[k], t1 = (hi[k] - o[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    leave = std::min(leave, t1);
  }
  return enter <= leave ? enter : std::numeric_limits<double>::infinity();
}

bool Inside(const Eigen::Vector3d& p, const BoxLook& b) {
  return p.x() >= b.x0 && p.x() <= b.x1 && p.y() >= b.y0 && p.y() <= b.y1 && p.z() >= 0.0 &&
         p.z() <= b.height;
}

}  // namespace

struct GroundRenderer::State {
  State(const Scenario& s, const Appearance& a) : scenario(s), look(a) {}

  const Scenario& scenario;
  const Appearance& look;
  int width = 0, height = 0, s = 1;
  // Per pixel (row-major), its s^2 sub-pixel rays as normalised camera coordinates (x, y), z = 1.
  std::vector<float> rays;
  std::vector<SetToDraw> sets;
  std::uint64_t texture_seed = 0;
  std::uint64_t noise_seed = 0;

  float ShadeRay(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, double origin_x, double x,
                 double y) const;
  // The road point (rx, ry) in a set's coordinates (along, across): along its lines' direction
  // and across them, the offsets' axis; past the curve's start, the along coordinate is the arc
  // length on the circle of offset 0 and across the offset of the point's circle.
  Eigen::Vector2d LineCoordinates(const SetToDraw& set, double rx, double ry) const;
};

namespace {

const Scenario& CheckedForRendering(const Scenario& scenario) {
  scenario.Check();
  if (!scenario.appearance) {
    throw InputError("appearance: missing: the scenario does not say how the ground looks");
  }
  return scenario;
}

}  // namespace

GroundRenderer::GroundRenderer(const Scenario& scenario,
                               std::vector<std::vector<double>> line_offsets)
    : state_(std::make_unique<State>(CheckedForRendering(scenario), *scenario.appearance)) {
  State& st = *state_;
  const CameraIntrinsics& camera = scenario.camera;
  const Appearance& a = st.look;
  st.width = camera.width;
  st.height = camera.height;
  st.s = a.supersampling;
  st.texture_seed = sim::StreamSeed(scenario.seed, sim::kRenderTextureStream);
  st.noise_seed = sim::StreamSeed(scenario.seed, sim::kRenderNoiseStream);
  if (line_offsets.empty()) {
    for (const LineSet& set : scenario.line_sets) line_offsets.push_back(set.offsets);
  }
  for (std::size_t k = 0; k < scenario.line_sets.size(); ++k) {
    const LineSet& set = scenario.line_sets[k];
    const double angle = set.direction_deg * kDegToRad;
    SetToDraw draw;
    draw.along = Eigen::Vector2d(std::cos(angle), std::sin(angle));
    draw.across = Eigen::Vector2d(-std::sin(angle), std::cos(angle));
    const auto found = a.markings.find(set.name);
    const LineSetLook set_look = found == a.markings.end() ? LineSetLook{} : found->second;
    for (std::size_t j = 0; j < set.offsets.size(); ++j) {
      const MarkingLook& m = set_look.lines.empty() ? set_look.look : set_look.lines[j];
      if (m.paint == MarkingPaint::kEdge) {
        EdgeToDraw edge;
        edge.offset = line_offsets.at(k).at(j);
        edge.side = set.offsets[j] < 0.0 ? -1.0 : 1.0;  // away from offset 0 (the listed one)
        edge.grey = static_cast<float>(*m.far_grey);
        draw.edges.push_back(edge);
        continue;
      }
      LineToDraw line;
      line.offset = line_offsets.at(k).at(j);
      line.half_width = 0.5 * m.width;
      line.grey = static_cast<float>(
          m.grey.value_or(m.paint == MarkingPaint::kBright ? a.bright_grey : a.dark_grey));
      line.dashed = m.dashed;
      line.dash = m.dash;
      line.period = m.dash + m.gap;
      line.phase = m.dash_phase;
      draw.lines.push_back(line);
    }
    st.sets.push_back(std::move(draw));
  }

  // The rays, once: the raw sub-pixels of each row undistorted together.
  const int s = st.s;
  const std::size_t per_pixel = static_cast<std::size_t>(s) * s;
  st.rays.resize(static_cast<std::size_t>(st.width) * st.height * per_pixel * 2);
  cv::parallel_for_(cv::Range(0, st.height), [&](const cv::Range& range) {
    std::vector<Eigen::Vector2d> raw(static_cast<std::size_t>(st.width) * per_pixel);
    for (int j = range.start; j < range.end; ++j) {
      std::size_t n = 0;
      for (int i = 0; i < st.width; ++i) {
        for (int p = 0; p < s; ++p) {
          for (int q = 0; q < s; ++q) {
            // A rotated grid: sub-pixel (p, q) at column p s + q and row q s + p of s^2.
            const double dx = (p * s + q + 0.5) / (s * s) - 0.5;
            const double dy = (q * s + p + 0.5) / (s * s) - 0.5;
            raw[n++] = Eigen::Vector2d(i + dx, j + dy);
          }
        }
      }
      const std::vector<Eigen::Vector2d> ideal = UndistortPixels(camera, raw);
      float* out = &st.rays[static_cast<std::size_t>(j) * st.width * per_pixel * 2];
      for (std::size_t k = 0; k < ideal.size(); ++k) {
        out[2 * k] = static_cast<float>((ideal[k].x() - camera.cx) / camera.fx);
        out[2 * k + 1] = static_cast<float>((ideal[k].y() - camera.cy) / camera.fy);
      }
    }
  });
}

GroundRenderer::~GroundRenderer() = default;

Eigen::Vector2d GroundRenderer::State::LineCoordinates(const SetToDraw& set, double rx,
                                                       double ry) const {
  const double along = set.along.x() * rx + set.along.y() * ry;
  const double across = set.across.x() * rx + set.across.y() * ry;
  if (!look.curve || !(along > look.curve->start)) return Eigen::Vector2d(along, across);
  // The arcs are concentric about (start, radius) in (along, across).
  const double radius = 1.0 / look.curve->curvature;
  const double sign = radius > 0.0 ? 1.0 : -1.0;
  const double dx = along - look.curve->start;
  const double r = std::hypot(dx, across - radius);
  const double angle = std::atan2(dx, sign * (radius - across));  // in (0, pi)
  return Eigen::Vector2d(look.curve->start + std::abs(radius) * angle, radius - sign * r);
}

float GroundRenderer::State::ShadeRay(const Eigen::Matrix3d& r, const Eigen::Vector3d& t,
                                      double origin_x, double x, double y) const {
  const Eigen::Vector3d d = r * Eigen::Vector3d(x, y, 1.0);
  // Not a ray at all: a point the lens model does not reach.
  if (!d.allFinite()) return static_cast<float>(look.sky_grey);
  // The nearest obstacle the ray enters, in the road frame (the camera outside every box).
  double nearest = std::numeric_limits<double>::infinity();
  float obstacle = 0.0f;
  if (!look.obstacles.empty()) {
    const Eigen::Vector3d o(t.x() + origin_x, t.y(), t.z());
    for (const BoxLook& b : look.obstacles) {
      const double enter = RayEntersBox(o, d, b);
      if (enter < nearest) {
        nearest = enter;
        obstacle = static_cast<float>(b.grey);
      }
    }
  }
  // Not down towards the ground: the sky, unless an obstacle is in the way.
  if (!(d.z() < 0.0)) return nearest < kInf ? obstacle : static_cast<float>(look.sky_grey);
  const double lambda = -t.z() / d.z();
  if (nearest < lambda) return obstacle;
  if (lambda > kMaxGroundDistance) return static_cast<float>(look.ground_grey);
  // The ground point in G, then in the road frame (the X origin of G at road X origin_x).
  const double gx = t.x() + lambda * d.x(), gy = t.y() + lambda * d.y();
  const double rx = gx + origin_x, ry = gy;
  if (look.chessboard) {
    const BoardLook& b = *look.chessboard;
    const double bx = rx - b.origin.x(), by = -(ry - b.origin.y());
    const double border = b.border < 0.0 ? b.square : b.border;
    const double x0 = -b.square, x1 = b.columns * b.square;
    const double y0 = -b.square, y1 = b.rows * b.square;
    if (bx >= x0 - border && bx < x1 + border && by >= y0 - border && by < y1 + border) {
      if (bx < x0 || bx >= x1 || by < y0 || by >= y1) return static_cast<float>(b.white);
      const auto ci = static_cast<long>(std::floor(bx / b.square)) + 1;
      const auto cj = static_cast<long>(std::floor(by / b.square)) + 1;
      return static_cast<float>((ci + cj) % 2 == 0 ? b.black : b.white);
    }
  }
  for (const SetToDraw& set : sets) {
    const Eigen::Vector2d at = LineCoordinates(set, rx, ry);
    const double along = at.x(), across = at.y();
    for (const LineToDraw& line : set.lines) {
      if (std::abs(across - line.offset) > line.half_width) continue;
      if (line.dashed) {
        double phase = std::fmod(along - line.phase, line.period);
        if (phase < 0.0) phase += line.period;
        if (phase >= line.dash) continue;
      }
      return line.grey;
    }
  }
  // The surface: beyond the outermost edge of the first set that has one on this side, else
  // the ground.
  double surface = look.ground_grey;
  for (const SetToDraw& set : sets) {
    if (set.edges.empty()) continue;
    const double across = LineCoordinates(set, rx, ry).y();
    const EdgeToDraw* outermost = nullptr;
    for (const EdgeToDraw& edge : set.edges) {
      if (edge.side * (across - edge.offset) > 0.0 &&
          (outermost == nullptr || edge.side * edge.offset > outermost->side * outermost->offset)) {
        outermost = &edge;
      }
    }
    if (outermost != nullptr) {
      surface = outermost->grey;
      break;
    }
  }
  double texture = 0.0;
  if (look.texture_amplitude > 0.0) {
    double scale = look.texture_scale, weight = 1.0, total = 0.0;
    for (std::uint64_t octave = 0; octave < 3; ++octave) {
      texture += weight * ValueNoise(texture_seed + octave, rx / scale, ry / scale);
      total += weight;
      scale *= 0.5;
      weight *= 0.5;
    }
    texture *= look.texture_amplitude / total;
  }
  return static_cast<float>(surface + texture);
}

GreyImage<float> GroundRenderer::Shade(const GroundFromCamera& camera,
                                       double ground_origin_x) const {
  const State& st = *state_;
  GreyImage<float> image;
  image.width = st.width;
  image.height = st.height;
  image.values.resize(static_cast<std::size_t>(st.width) * st.height);
  const std::size_t per_pixel = static_cast<std::size_t>(st.s) * st.s;
  const Eigen::Matrix3d r = camera.rotation;
  const Eigen::Vector3d t = camera.translation;
  const Eigen::Vector3d centre(t.x() + ground_origin_x, t.y(), t.z());
  for (std::size_t k = 0; k < st.look.obstacles.size(); ++k) {
    if (Inside(centre, st.look.obstacles[k])) {
      throw InputError("appearance.obstacles[" + std::to_string(k) +
                       "]: the camera is inside this box (at road X " + std::to_string(centre.x()) +
                       " m, Y " + std::to_string(centre.y()) + " m, Z " +
                       std::to_string(centre.z()) + " m)");
    }
  }
  cv::parallel_for_(cv::Range(0, st.height), [&](const cv::Range& range) {
    for (int j = range.start; j < range.end; ++j) {
      for (int i = 0; i < st.width; ++i) {
        const std::size_t pixel = static_cast<std::size_t>(j) * st.width + i;
        const float* ray = &st.rays[pixel * per_pixel * 2];
        double sum = 0.0;
        for (std::size_t k = 0; k < per_pixel; ++k) {
          sum += st.ShadeRay(r, t, ground_origin_x, ray[2 * k], ray[2 * k + 1]);
        }
        image.values[pixel] = static_cast<float>(sum / static_cast<double>(per_pixel));
      }
    }
  });
  return image;
}

GreyImage<std::uint8_t> GroundRenderer::Render(const GroundFromCamera& camera,
                                               double ground_origin_x, int frame) const {
  const State& st = *state_;
  GreyImage<float> shaded = Shade(camera, ground_origin_x);
  cv::Mat values(st.height, st.width, CV_32F, shaded.values.data());
  if (st.look.blur_sigma > 0.0) {
    cv::Mat blurred;
    cv::GaussianBlur(values, blurred, cv::Size(0, 0), st.look.blur_sigma, st.look.blur_sigma,
                     cv::BORDER_REFLECT);
    blurred.copyTo(values);
  }
  GreyImage<std::uint8_t> image;
  image.width = st.width;
  image.height = st.height;
  image.values.resize(shaded.values.size());
  sim::Random rng(DeriveSeed(st.noise_seed, static_cast<std::uint64_t>(frame)));
  const double sigma = st.look.noise_sigma;
  for (std::size_t k = 0; k < shaded.values.size(); ++k) {
    double v = shaded.values[k];
    if (sigma > 0.0) v += sigma * rng.Normal();
    image.values[k] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
  }
  return image;
}

std::string GroundRenderer::Extension() const {
  return state_->look.format == ImageFormat::kPng ? "png" : "jpg";
}

std::string GroundRenderer::Encode(const GreyImage<std::uint8_t>& image) const {
  const cv::Mat mat(image.height, image.width, CV_8U,
                    const_cast<std::uint8_t*>(image.values.data()));
  std::vector<uchar> bytes;
  std::vector<int> params;
  if (state_->look.format == ImageFormat::kJpeg) {
    params = {cv::IMWRITE_JPEG_QUALITY, state_->look.jpeg_quality};
  } else {
    params = {cv::IMWRITE_PNG_COMPRESSION, 6};
  }
  if (!cv::imencode("." + Extension(), mat, bytes, params)) {
    throw Error("render: OpenCV could not encode the image as " + Extension());
  }
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace groundcal
