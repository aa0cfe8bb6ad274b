#include "groundcal/camera.h"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>

#include "check_util.h"
#include "groundcal/error.h"

namespace groundcal {
namespace {

bool ValidDistortionCount(size_t n) {
  return n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14;
}

cv::Matx33d CvK(const CameraIntrinsics& camera) {
  return cv::Matx33d(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
}

std::vector<Eigen::Vector2d> FromCv(const std::vector<cv::Point2d>& points) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(p.x, p.y);
  return out;
}

}  // namespace

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Matrix3d CameraIntrinsics::KInverse() const {
  Eigen::Matrix3d k;
  k << 1.0 / fx, 0.0, -cx / fx, 0.0, 1.0 / fy, -cy / fy, 0.0, 0.0, 1.0;
  return k;
}

bool CameraIntrinsics::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

// OpenCV's distortion model without the tilted sensor (coefficients k1 k2 p1 p2 k3 k4 k5 k6
// s1 s2 s3 s4, missing ones zero) in normalised coordinates, with its 2x2 Jacobian.
struct Distortion {
  double k[12] = {0};
  bool rational = false;  // k4, k5, k6 in use
  bool prism = false;     // s1 .. s4 in use

  explicit Distortion(const std::vector<double>& c) {
    for (size_t i = 0; i < c.size() && i < 12; ++i) k[i] = c[i];
    rational = k[5] != 0.0 || k[6] != 0.0 || k[7] != 0.0;
    prism = k[8] != 0.0 || k[9] != 0.0 || k[10] != 0.0 || k[11] != 0.0;
  }

  // `radial_factor`, when given, receives the radial factor (1 + k1 r^2 + ...) / (1 + k4 r^2 +
  // ...).
  Eigen::Vector2d Apply(const Eigen::Vector2d& p, Eigen::Matrix2d* jacobian,
                        double* radial_factor = nullptr) const {
    const double k1 = k[0], k2 = k[1], p1 = k[2], p2 = k[3], k3 = k[4];
    const double x = p.x(), y = p.y();
    const double r2 = x * x + y * y;
    const double a = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    double radial = a, b = 1.0;
    if (rational) {
      b = 1.0 + r2 * (k[5] + r2 * (k[6] + r2 * k[7]));
      radial = a / b;
    }
    Eigen::Vector2d out(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                        y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
    if (radial_factor != nullptr) *radial_factor = radial;
    double dsx = 0.0, dsy = 0.0;
    if (prism) {
      out.x() += r2 * (k[8] + k[9] * r2);
      out.y() += r2 * (k[10] + k[11] * r2);
      dsx = k[8] + 2.0 * k[9] * r2;
      dsy = k[10] + 2.0 * k[11] * r2;
    }
    if (jacobian != nullptr) {
      const double da = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
      double dradial = da;  // d radial / d r2
      if (rational) {
        const double db = k[5] + r2 * (2.0 * k[6] + 3.0 * k[7] * r2);
        dradial = (da * b - a * db) / (b * b);
      }
      (*jacobian)(0, 0) =
          radial + 2.0 * x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x + 2.0 * x * dsx;
      (*jacobian)(0, 1) = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y + 2.0 * y * dsx;
      (*jacobian)(1, 0) = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y + 2.0 * x * dsy;
      (*jacobian)(1, 1) =
          radial + 2.0 * y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x + 2.0 * y * dsy;
    }
    return out;
  }
};

// ---- the plausibility check -------------------------------------------------------------------

namespace {

// A number for a message about a limit: 4 significant digits, whole numbers up to 1e9 in full.
std::string Short(double value) {
  std::ostringstream out;
  if (std::abs(value) >= 1e4 && std::abs(value) < 1e9) {
    out << std::fixed << std::setprecision(0) << value;
  } else {
    out << std::setprecision(4) << value;
  }
  return out.str();
}

constexpr double kDegree = 3.14159265358979323846 / 180.0;

// Where the distortion stops being one to one before it covers the disc through the image corner
// farthest from the principal point, as a message; empty when it is one to one there. Walks out
// along 64 rays from the principal point in undistorted normalised coordinates, 0.25 deg of
// field angle at a time, and requires at every step a positive radial factor, a positive Jacobian
// determinant (the orientation kept) and a distorted radius that still grows, until the distorted
// radius reaches the corner's. (The tilted sensor, a projective map after the distortion, is left
// out: within kMaxSensorTiltDeg it is one to one.) About 20 000 evaluations of the model.
std::string DistortionFold(const CameraIntrinsics& camera) {
  const Distortion model(camera.distortion);
  double corner = 0.0;         // normalised distorted radius of the farthest corner
  double corner_pixels = 0.0;  // and its distance in pixels
  for (const double u : {-0.5, camera.width - 0.5}) {
    for (const double v : {-0.5, camera.height - 0.5}) {
      const double r = std::hypot((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy);
      if (r > corner) {
        corner = r;
        corner_pixels = std::hypot(u - camera.cx, v - camera.cy);
      }
    }
  }
  const auto pixels = [&camera](const Eigen::Vector2d& d) {
    return std::hypot(camera.fx * d.x(), camera.fy * d.y());
  };
  constexpr int kRays = 64;
  constexpr int kSteps = 359;  // field angles 0.25 .. 89.75 deg
  for (int ray = 0; ray < kRays; ++ray) {
    const double phi = 2.0 * 3.14159265358979323846 * ray / kRays;
    const Eigen::Vector2d direction(std::cos(phi), std::sin(phi));
    Eigen::Vector2d previous = Eigen::Vector2d::Zero();
    bool reached = false;
    for (int step = 1; step <= kSteps && !reached; ++step) {
      const Eigen::Vector2d p = std::tan(step * 0.25 * kDegree) * direction;
      Eigen::Matrix2d jacobian;
      double radial = 0.0;
      const Eigen::Vector2d d = model.Apply(p, &jacobian, &radial);
      const bool valid = radial > 0.0 && jacobian.determinant() > 0.0 &&
                         d.norm() > previous.norm() && d.allFinite();
      if (!valid) {
        return "the distortion folds back " + Short(pixels(previous)) +
               " px from the principal point (towards " + Short(phi / kDegree) +
               " deg, at a field angle of " + Short(step * 0.25) +
               " deg), inside the image, whose farthest corner is " + Short(corner_pixels) +
               " px away: a lens maps the image one to one, so these coefficients are not valid "
               "across the image";
      }
      previous = d;
      reached = d.norm() >= corner;
    }
    if (!reached) {
      return "the distortion maps a field angle of 89.75 deg to " + Short(pixels(previous)) +
             " px from the principal point (towards " + Short(phi / kDegree) +
             " deg), short of the image's farthest corner: these coefficients are not valid "
             "across the image";
    }
  }
  return "";
}

}  // namespace

void CameraIntrinsics::Check(const std::string& source, const std::string& path) const {
  using internal::FormatDouble;
  const auto fail = [&](const std::string& key, const std::string& what) {
    internal::FailInput(source, internal::PathKey(path, key.c_str()), what);
  };
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  for (const auto& [key, side] :
       {std::pair<const char*, int>{"width", width}, {"height", height}}) {
    if (side <= 0) fail(key, "must be a positive integer, got " + std::to_string(side));
  }
  for (const auto& [key, side] :
       {std::pair<const char*, int>{"width", width}, {"height", height}}) {
    if (side > kMaxImageSide) {
      fail(key, std::to_string(side) + " pixels is implausible: at most " +
                    std::to_string(kMaxImageSide) + " per side");
    }
  }
  for (const auto& [key, f] : {std::pair<const char*, double>{"fx", fx}, {"fy", fy}}) {
    if (!std::isfinite(f)) fail(key, "must be finite, got " + FormatDouble(f));
    if (!(f > 0.0)) fail(key, "must be > 0, got " + FormatDouble(f));
  }
  for (const auto& [key, c] : {std::pair<const char*, double>{"cx", cx}, {"cy", cy}}) {
    if (!std::isfinite(c)) fail(key, "must be finite, got " + FormatDouble(c));
  }
  if (!ValidDistortionCount(distortion.size())) {
    fail("distortion", "expected 0, 4, 5, 8, 12 or 14 coefficients in OpenCV's order, got " +
                           std::to_string(distortion.size()));
  }
  for (size_t k = 0; k < distortion.size(); ++k) {
    internal::CheckFiniteInput(
        source, internal::PathIndex(internal::PathKey(path, "distortion"), k), distortion[k]);
  }

  // Plausibility. The field of view across the image's longer side, from each focal length.
  const double side = std::max(width, height);
  const double f_min = side / (2.0 * std::tan(kMaxFieldOfViewDeg / 2.0 * kDegree));
  const double f_max = side / (2.0 * std::tan(kMinFieldOfViewDeg / 2.0 * kDegree));
  for (const auto& [key, f] : {std::pair<const char*, double>{"fx", fx}, {"fy", fy}}) {
    if (f < f_min || f > f_max) {
      fail(key, FormatDouble(f) + " px is implausible: it gives a field of view of " +
                    Short(2.0 * std::atan(side / (2.0 * f)) / kDegree) + " deg across the " + size +
                    " image's longer side; the limits are " + Short(kMinFieldOfViewDeg) + " to " +
                    Short(kMaxFieldOfViewDeg) + " deg (" + key + " from " + Short(f_min) + " to " +
                    Short(f_max) + " px)");
    }
  }
  if (fx > kMaxPixelAspect * fy || fy > kMaxPixelAspect * fx) {
    fail("fy", "fx / fy = " + Short(fx / fy) +
                   " is implausible: real pixels are square to a few percent; the limit is a "
                   "factor of " +
                   Short(kMaxPixelAspect) + " either way");
  }
  // The principal point, like an observed pixel, at most one image size outside the image.
  for (const auto& [key, c, n] :
       {std::tuple<const char*, double, int>{"cx", cx, width}, {"cy", cy, height}}) {
    if (c < -n || c > 2.0 * n) {
      fail(key, FormatDouble(c) + " puts the principal point too far outside the " + size +
                    " image (allowed: " + key + " in [" + std::to_string(-n) + ", " +
                    std::to_string(2 * n) + "])");
    }
  }
  if (distortion.size() == 14) {
    for (size_t k = 12; k < 14; ++k) {
      if (std::abs(distortion[k]) > kMaxSensorTiltDeg * kDegree) {
        internal::FailInput(source, internal::PathIndex(internal::PathKey(path, "distortion"), k),
                            std::string(k == 12 ? "tau_x" : "tau_y") + " = " +
                                FormatDouble(distortion[k]) + " rad (" +
                                Short(distortion[k] / kDegree) +
                                " deg) is an implausible sensor tilt: at most " +
                                Short(kMaxSensorTiltDeg) + " deg");
      }
    }
  }
  if (HasDistortion()) {
    const std::string fold = DistortionFold(*this);
    if (!fold.empty()) fail("distortion", fold);
  }
}

namespace {

// Newton's method on the distortion model (quadratic convergence, a few steps to machine
// precision), run until the model misses the observation by less than 1e-9 (normalised units),
// and one step more: that step lands at machine precision (checked by the tests against OpenCV's
// projectPoints to ~1e-13 px).

// The start: the inverse of the radial part as a series in the distorted radius,
// r_u = r_d (1 + b1 r_d^2 + b2 r_d^4 + b3 r_d^6), b1 = -k1, b2 = 3 k1^2 - k2,
// b3 = -12 k1^3 + 8 k1 k2 - k3; close enough that Newton needs about two steps fewer than from
// the distorted point itself (which is the start with the rational model).
Eigen::Vector2d NewtonStart(const Distortion& model, const Eigen::Vector2d& distorted) {
  if (model.rational) return distorted;
  const double k1 = model.k[0], k2 = model.k[1], k3 = model.k[4];
  const double r2 = distorted.squaredNorm();
  const double scale =
      1.0 +
      r2 * (-k1 + r2 * ((3.0 * k1 * k1 - k2) + r2 * (-12.0 * k1 * k1 * k1 + 8.0 * k1 * k2 - k3)));
  return scale > 0.0 ? Eigen::Vector2d(scale * distorted) : distorted;
}

// The squared tolerance on the model's miss for `distorted`.
double NewtonTolerance2(const Eigen::Vector2d& distorted) {
  const double tolerance = 1e-9 * (1.0 + distorted.norm());
  return tolerance * tolerance;
}

// One Newton step from *p.
struct NewtonStepResult {
  double miss2 = -1.0;  // |model(p) - distorted|^2 at the start of the step; -1: singular
  // The start of the step lies where the model is a valid lens: its Jacobian keeps the
  // orientation and its radial factor is positive. Where a strong lens's polynomial folds over
  // (beyond the field it was calibrated on), Newton can find a second, spurious root on the far
  // side of the image; this flag rejects it.
  bool valid = false;
};
NewtonStepResult NewtonStep(const Distortion& model, const Eigen::Vector2d& distorted,
                            Eigen::Vector2d* p) {
  Eigen::Matrix2d jacobian;
  double radial = 0.0;
  const Eigen::Vector2d f = model.Apply(*p, &jacobian, &radial) - distorted;
  const double det = jacobian(0, 0) * jacobian(1, 1) - jacobian(0, 1) * jacobian(1, 0);
  NewtonStepResult out;
  if (!(std::abs(det) > 1e-12)) return out;  // *p left as it is
  const double inv = 1.0 / det;
  p->x() -= (jacobian(1, 1) * f.x() - jacobian(0, 1) * f.y()) * inv;
  p->y() -= (jacobian(0, 0) * f.y() - jacobian(1, 0) * f.x()) * inv;
  out.miss2 = f.squaredNorm();
  out.valid = det > 0.0 && radial > 0.0;
  return out;
}

// Whether a step ended Newton's method at an acceptable solution.
bool Converged(const NewtonStepResult& step, double tolerance2) {
  return step.miss2 >= 0.0 && step.miss2 <= tolerance2 && step.valid;
}

// Newton from *p until converged. Returns false when it does not converge (far outside the
// lens's valid region) or converges to a spurious root, so that the caller falls back to OpenCV.
bool UndistortNormalised(const Distortion& model, const Eigen::Vector2d& distorted,
                         Eigen::Vector2d* p) {
  const double tolerance2 = NewtonTolerance2(distorted);
  for (int iteration = 0; iteration < 20; ++iteration) {
    const NewtonStepResult step = NewtonStep(model, distorted, p);
    if (step.miss2 < 0.0) return false;
    if (step.miss2 <= tolerance2) return step.valid;
  }
  return false;  // not converged
}

}  // namespace

std::vector<Eigen::Vector2d> UndistortPixels(const CameraIntrinsics& camera,
                                             const std::vector<Eigen::Vector2d>& raw) {
  if (raw.empty() || !camera.HasDistortion()) return raw;
  std::vector<Eigen::Vector2d> out(raw.size());
  std::vector<size_t> fallback;
  const bool tilted = camera.distortion.size() == 14 &&
                      (camera.distortion[12] != 0.0 || camera.distortion[13] != 0.0);
  if (!tilted) {
    const Distortion model(camera.distortion);
    // The first steps for a block of points together: the points are independent, so the
    // processor overlaps their steps, where one point's steps must wait for each other. Three
    // steps bring nearly every point to the tolerance (from the series start); the others go on
    // alone. Blocks small enough to stay in the first-level cache.
    constexpr size_t kBlock = 64;
    std::array<Eigen::Vector2d, kBlock> d, u;
    std::array<bool, kBlock> converged;
    for (size_t begin = 0; begin < raw.size(); begin += kBlock) {
      const size_t n = std::min(kBlock, raw.size() - begin);
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d& r = raw[begin + i];
        d[i] = Eigen::Vector2d((r.x() - camera.cx) / camera.fx, (r.y() - camera.cy) / camera.fy);
        u[i] = NewtonStart(model, d[i]);
      }
      for (int step = 0; step < 3; ++step) {
        for (size_t i = 0; i < n; ++i) {
          converged[i] = Converged(NewtonStep(model, d[i], &u[i]), NewtonTolerance2(d[i]));
        }
      }
      for (size_t i = 0; i < n; ++i) {
        if (converged[i] || UndistortNormalised(model, d[i], &u[i])) {
          out[begin + i] =
              Eigen::Vector2d(camera.fx * u[i].x() + camera.cx, camera.fy * u[i].y() + camera.cy);
        } else {
          fallback.push_back(begin + i);
        }
      }
    }
  } else {
    for (size_t i = 0; i < raw.size(); ++i) fallback.push_back(i);
  }
  if (fallback.empty()) return out;
  // The tilted sensor, or points where Newton did not converge: OpenCV's fixed-point iteration,
  // run for 40 steps rather than its default 5 (a COUNT criterion alone: OpenCV's EPS test
  // reprojects every point at every step).
  std::vector<cv::Point2d> src, dst;
  for (size_t i : fallback) src.emplace_back(raw[i].x(), raw[i].y());
  const cv::Mat dist(camera.distortion, /*copyData=*/true);
  const cv::Matx33d k = CvK(camera);
  cv::undistortPoints(src, dst, k, dist, cv::noArray(), k,
                      cv::TermCriteria(cv::TermCriteria::COUNT, 40, 0.0));
  for (size_t j = 0; j < fallback.size(); ++j)
    out[fallback[j]] = Eigen::Vector2d(dst[j].x, dst[j].y);
  return out;
}

Eigen::Vector2d UndistortPixel(const CameraIntrinsics& camera, const Eigen::Vector2d& raw) {
  return UndistortPixels(camera, {raw}).front();
}

std::vector<Eigen::Vector2d> DistortPixels(const CameraIntrinsics& camera,
                                           const std::vector<Eigen::Vector2d>& ideal) {
  if (ideal.empty() || !camera.HasDistortion()) return ideal;
  std::vector<cv::Point3d> rays;
  rays.reserve(ideal.size());
  for (const auto& p : ideal) {
    rays.emplace_back((p.x() - camera.cx) / camera.fx, (p.y() - camera.cy) / camera.fy, 1.0);
  }
  std::vector<cv::Point2d> out;
  const cv::Mat dist(camera.distortion, /*copyData=*/true);
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CvK(camera), dist, out);
  return FromCv(out);
}

Eigen::Vector2d DistortPixel(const CameraIntrinsics& camera, const Eigen::Vector2d& ideal) {
  return DistortPixels(camera, {ideal}).front();
}

}  // namespace groundcal
