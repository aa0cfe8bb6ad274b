// Observing the ground from one frame's camera (observation.h).
#include "observation.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

#include "groundcal/projection.h"

namespace groundcal::sim {
namespace {

// A raw pixel must undistort back to its ideal pixel within this (px), or it is not emitted:
// it would lie where OpenCV's distortion polynomial folds over, which no real lens shows.
constexpr double kRoundTripPx = 1e-9;
// Samples of a line segment when looking for its visible part (PointSpacing::kVisible), and
// bisection steps that then locate its ends.
constexpr int kVisibilitySamples = 101;
constexpr int kVisibilityBisections = 30;
// How far outside the image (in image sizes) a vanishing point may lie.
constexpr double kVanishingPointWiden = 100.0;

// The ideal pixel of a point of G (on the road surface when z != 0).
std::optional<Eigen::Vector2d> Project(const Eigen::Matrix3d& K, const GroundFromCamera& pose,
                                       const Eigen::Vector3d& point) {
  if (point.z() == 0.0) return ProjectGroundPoint(K, pose, point.head<2>());
  // A point at height z seen from the camera is the ground point seen from a camera z lower.
  GroundFromCamera lowered = pose;
  lowered.translation.z() -= point.z();
  return ProjectGroundPoint(K, lowered, point.head<2>());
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

// The point of G at (x, y), on the road surface when lines lie on the profile.
Eigen::Vector3d PointOnGround(const Context& c, const FrameGeometry& g, double x, double y) {
  const double z = c.scenario.lines_on_profile ? SurfaceElevation(c.road, c.scenario.vehicle.track,
                                                                  x + g.ground_origin_x, y)
                                               : 0.0;
  return Eigen::Vector3d(x, y, z);
}

}  // namespace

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

Eigen::Vector2d Quantize(const Context& c, const Eigen::Vector2d& pixel) {
  const std::optional<int>& decimals = c.scenario.observation.pixel_decimals;
  if (!decimals) return pixel;
  // An integer divided by a power of ten is the double nearest to the decimal number, which
  // the writer then prints with no more digits than `decimals`.
  const double scale = std::pow(10.0, *decimals);
  return Eigen::Vector2d(std::round(pixel.x() * scale) / scale,
                         std::round(pixel.y() * scale) / scale);
}

bool InImage(const CameraIntrinsics& camera, const Eigen::Vector2d& p, double margin) {
  return p.x() >= margin && p.x() <= camera.width - 1.0 - margin && p.y() >= margin &&
         p.y() <= camera.height - 1.0 - margin;
}

namespace {

// The ideal pixel of the point at s on the line offset * w + s * u.
std::optional<Eigen::Vector2d> LinePixel(const Context& c, const FrameGeometry& g,
                                         const LineSet& set, double offset, double s) {
  const Eigen::Vector3d p = offset * set.Normal() + s * set.Direction();
  return Project(c.K, g.pose, PointOnGround(c, g, p.x(), p.y()));
}

// The part [a, b] of the segment [s0, s1] of a line that is visible in the image, or nullopt
// when no sample of it is: kVisibilitySamples samples, then bisection at either end.
std::optional<std::pair<double, double>> VisiblePart(const Context& c, const FrameGeometry& g,
                                                     const LineSet& set, double offset, double s0,
                                                     double s1) {
  // Whether the point at s is seen: inside the image by a margin that noise (3 sigma) rarely
  // crosses, so that the end points of the visible part are kept.
  const double margin = 3.0 * c.scenario.observation.sigma_px;
  const auto seen = [&](const std::vector<double>& at) {
    std::vector<std::optional<Eigen::Vector2d>> ideal;
    for (double s : at) ideal.push_back(LinePixel(c, g, set, offset, s));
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
  if (first < 0) return std::nullopt;
  // Bisection between the last unseen and the first seen sample at either end.
  const auto edge = [&](double in, double out) {
    for (int k = 0; k < kVisibilityBisections; ++k) {
      const double mid = 0.5 * (in + out);
      (seen({mid})[0] ? in : out) = mid;
    }
    return in;
  };
  const auto at = [&](int i) { return samples[static_cast<size_t>(i)]; };
  const double a = first > 0 ? edge(at(first), at(first - 1)) : at(first);
  const double b = last < kVisibilitySamples - 1 ? edge(at(last), at(last + 1)) : at(last);
  return std::make_pair(a, b);
}

// Where the points of a line are laid, as s along it from offset * w: points_per_line of them
// evenly over the part inside the observed region (PointSpacing::kRange) or over the visible
// part of that (kVisible); none when that part is empty.
std::vector<double> LaidPoints(const Context& c, const FrameGeometry& g, const LineSet& set,
                               double offset) {
  const ObservationOptions& o = c.scenario.observation;
  const Eigen::Vector3d u = set.Direction(), w = set.Normal();
  const Eigen::Vector3d& t = g.pose.translation;
  // X(s) = offset w.x + s u.x, Y(s) = offset w.y + s u.y inside the observed region.
  const auto along_x = LinearInterval(offset * w.x() - t.x(), u.x(), o.range_near, o.range_far);
  const auto along_y = LinearInterval(offset * w.y() - t.y(), u.y(), -o.half_width, o.half_width);
  if (!along_x || !along_y) return {};
  const double s0 = std::max(along_x->first, along_y->first);
  const double s1 = std::min(along_x->second, along_y->second);
  if (!(s0 <= s1)) return {};
  if (o.spacing != PointSpacing::kVisible) return Linspace(s0, s1, o.points_per_line);
  const auto visible = VisiblePart(c, g, set, offset, s0, s1);
  if (!visible) return {};
  return Linspace(visible->first, visible->second, o.points_per_line);
}

}  // namespace

std::vector<Eigen::Vector2d> ObserveLine(const Context& c, const FrameGeometry& g,
                                         const LineSet& set, double offset, Random& rng) {
  const ObservationOptions& o = c.scenario.observation;
  const std::vector<double> params = LaidPoints(c, g, set, offset);
  // The random numbers of every laid point are drawn whether it is seen or not, so that one
  // point's visibility does not shift the noise of the others.
  const Eigen::Vector3d image_line = ImageOfGroundLine(c.K, g.pose, set.Direction(), offset);
  const Eigen::Vector2d normal = image_line.head<2>().normalized();
  std::vector<std::optional<Eigen::Vector2d>> ideal;
  std::vector<Eigen::Vector2d> noise;
  for (double s : params) {
    std::optional<Eigen::Vector2d> pixel = LinePixel(c, g, set, offset, s);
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

}  // namespace groundcal::sim
