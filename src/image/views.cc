// Overlays and bird's-eye views (views.h).
#include "groundcal/views.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "detect_internal.h"
#include "groundcal/camera.h"
#include "groundcal/detect.h"
#include "groundcal/error.h"
#include "groundcal/image_source.h"
#include "groundcal/line_fit.h"
#include "groundcal/projection.h"

namespace groundcal {
namespace {

constexpr double kMaxViewPixels = 20000.0;

// Colours (BGR) of the lines of a frame, in turn.
const cv::Scalar kPalette[] = {{0, 0, 255},   {0, 200, 0},   {255, 80, 0},  {0, 200, 255},
                               {255, 0, 255}, {255, 255, 0}, {0, 128, 255}, {128, 0, 255}};
const cv::Scalar kTarget(255, 255, 255);
const cv::Scalar kGrid(160, 160, 160);
const cv::Scalar kHorizon(0, 255, 255);
const cv::Scalar kRefused(40, 40, 255);

cv::Point2d ToCv(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

// An 8-bit BGR copy of the photo.
cv::Mat Colour(const cv::Mat& photo) {
  const cv::Mat grey = ToGrey8(photo, "the photo");
  if (photo.channels() == 3 && photo.depth() == CV_8U) return photo.clone();
  cv::Mat colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  return colour;
}

bool Inside(const cv::Mat& image, const Eigen::Vector2d& p, double margin = 0.0) {
  return p.x() >= -margin && p.y() >= -margin && p.x() <= image.cols - 1 + margin &&
         p.y() <= image.rows - 1 + margin;
}

// Draws the ideal-pixel polyline `ideal` through the camera's distortion, segment by segment,
// where both ends lie near the image.
void DrawIdealPolyline(cv::Mat& image, const CameraIntrinsics& camera,
                       const std::vector<Eigen::Vector2d>& ideal, const cv::Scalar& colour,
                       int thickness) {
  if (ideal.size() < 2) return;
  const std::vector<Eigen::Vector2d> raw = DistortPixels(camera, ideal);
  const double margin = 0.5 * std::max(image.cols, image.rows);
  for (std::size_t k = 1; k < raw.size(); ++k) {
    if (!Inside(image, raw[k - 1], margin) || !Inside(image, raw[k], margin)) continue;
    cv::line(image, ToCv(raw[k - 1]), ToCv(raw[k]), colour, thickness, cv::LINE_AA);
  }
}

// Samples of the ideal image line `l` across the image (its ideal-pixel extent, padded).
std::vector<Eigen::Vector2d> AcrossTheImage(const Eigen::Vector3d& l, const CameraIntrinsics& c) {
  std::vector<Eigen::Vector2d> out;
  const double pad = 0.25 * std::max(c.width, c.height);
  const int n = 64;
  if (std::abs(l.y()) >= std::abs(l.x())) {
    for (int k = 0; k <= n; ++k) {
      const double x = -pad + (c.width + 2 * pad) * k / n;
      out.emplace_back(x, -(l.x() * x + l.z()) / l.y());
    }
  } else {
    for (int k = 0; k <= n; ++k) {
      const double y = -pad + (c.height + 2 * pad) * k / n;
      out.emplace_back(-(l.y() * y + l.z()) / l.x(), y);
    }
  }
  return out;
}

// How many k (at most `cap`) with `first` + k `step` within [first, last]: 0 when the range is
// empty or not finite. Every loop over values drawn is bounded by one of these, so that the time
// a picture takes does not depend on the values (a pose at X = 1e16 once looped for ever: x +=
// step did not move x).
int Count(double first, double last, double step, int cap) {
  const double n = std::floor((last - first) / step) + 1.0;
  if (!std::isfinite(n) || !(n >= 1.0)) return 0;
  return static_cast<int>(std::min<double>(n, cap));
}

// The ground line {o w + s u} seen by `pose`, as ideal-pixel runs of points in front of the
// camera within `far` of it (a run breaks where the line leaves the view). Only the part of the
// line within `far` of the camera's foot is sampled, at most 801 points, whatever the pose.
std::vector<std::vector<Eigen::Vector2d>> GroundLineRuns(const Eigen::Matrix3d& K,
                                                         const GroundFromCamera& pose,
                                                         const Eigen::Vector2d& point,
                                                         const Eigen::Vector2d& u, double far) {
  std::vector<std::vector<Eigen::Vector2d>> runs(1);
  const Eigen::Vector2d foot = pose.translation.head<2>();
  const Eigen::Vector2d to_foot = foot - point;
  const double s0 = u.dot(to_foot);
  // The foot's distance from the line, and the half-length of the line's part within `far`.
  const double across = std::abs(u.x() * to_foot.y() - u.y() * to_foot.x());
  if (!(across < far) || !std::isfinite(s0)) return runs;
  const double half = std::sqrt(far * far - across * across);
  const double step = std::max(0.05, far / 400.0);
  // The samples s0 - far + k step (those of the whole window) that lie within `half` of s0.
  const double k0 = std::ceil((far - half) / step);
  const int n = Count(k0 * step, far + half, step, 802);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d g = point + (s0 - far + (k0 + k) * step) * u;
    double depth = 0.0;
    const std::optional<Eigen::Vector2d> p = ProjectGroundPoint(K, pose, g, &depth);
    if (!p || depth < 0.3 || (g - foot).norm() > far) {
      if (!runs.back().empty()) runs.emplace_back();
      continue;
    }
    runs.back().push_back(*p);
  }
  return runs;
}

// The grid's step: `step`, or 10, 100... times it where more than kMaxGridLines lines of it
// would span `length`.
constexpr int kMaxGridLines = 200;
double GridStep(double step, double length) {
  while (length / step > kMaxGridLines) step *= 10.0;
  return step;
}

void Text(cv::Mat& image, const std::string& text, int row, const cv::Scalar& colour) {
  const double scale = std::max(0.4, image.cols / 1600.0);
  const cv::Point at(8, row);
  const int fill = std::max(1, static_cast<int>(std::lround(2 * scale)));
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), fill + 2,
              cv::LINE_AA);
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, fill, cv::LINE_AA);
}

// `text` cut into lines of at most `width` characters, at spaces.
std::vector<std::string> Wrapped(const std::string& text, std::size_t width) {
  std::vector<std::string> lines(1);
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find(' ', begin);
    if (end == std::string::npos) end = text.size();
    const std::string word = text.substr(begin, end - begin);
    if (!lines.back().empty() && lines.back().size() + 1 + word.size() > width)
      lines.emplace_back();
    lines.back() += (lines.back().empty() ? "" : " ") + word;
    begin = end + 1;
  }
  return lines;
}

}  // namespace

void ViewOptions::Check() const {
  const auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(near) || !finite(far) || !(near >= 0.0) || !(far > near)) {
    throw InputError("view: near and far must be finite with 0 <= near < far");
  }
  if (!finite(half_width) || !(half_width > 0.0)) {
    throw InputError("view: half_width must be finite and > 0");
  }
  if (!finite(metres_per_pixel) || !(metres_per_pixel > 0.0) ||
      (far - near) / metres_per_pixel > kMaxViewPixels ||
      2.0 * half_width / metres_per_pixel > kMaxViewPixels) {
    throw InputError(
        "view: metres_per_pixel must be > 0, with the view at most 20000 pixels a side");
  }
  if (!finite(grid_step) || !(grid_step > 0.0)) {
    throw InputError("view: grid_step must be finite and > 0");
  }
}

cv::Mat DrawOverlay(const cv::Mat& photo, const Dataset& dataset, const Frame& frame,
                    const FrameResult* result, const ViewOptions& options) {
  options.Check();
  cv::Mat image = Colour(photo);
  const CameraIntrinsics& camera = dataset.camera;
  const Eigen::Matrix3d K = camera.K();
  const int thickness = std::max(1, image.cols / 640);
  const int line_height = static_cast<int>(28 * std::max(0.4, image.cols / 1600.0) / 0.5);
  int row = line_height;

  // The estimate's ground grid, target lines and horizon, under the detections.
  const bool solved = result != nullptr && result->ok && !frame.rejected;
  if (solved) {
    const GroundFromCamera pose = GroundFromCamera::FromPose(result->pose, dataset.camera_x);
    const double x0 = pose.translation.x();
    // Counted, not stepped: x + step is x itself where x is beyond 2^53 steps.
    const double x_step = GridStep(options.grid_step, options.far - options.near);
    const double x_first = std::ceil((x0 + options.near) / x_step);
    const int x_lines = Count(0.0, options.far - options.near, x_step, kMaxGridLines + 1);
    for (int k = 0; k < x_lines; ++k) {
      const double x = (x_first + k) * x_step;
      if (x > x0 + options.far) break;
      for (const auto& run : GroundLineRuns(K, pose, {x, 0.0}, {0.0, 1.0},
                                            std::hypot(options.far, options.half_width)))
        DrawIdealPolyline(image, camera, run, kGrid, 1);
    }
    const double y_step = GridStep(options.grid_step, 2.0 * options.half_width);
    const double y_first = -std::floor(options.half_width / y_step) * y_step;
    const int y_lines = Count(y_first, options.half_width, y_step, 2 * kMaxGridLines + 1);
    for (int k = 0; k < y_lines; ++k) {
      for (const auto& run :
           GroundLineRuns(K, pose, {x0, y_first + k * y_step}, {1.0, 0.0}, options.far))
        DrawIdealPolyline(image, camera, run, kGrid, 1);
    }
    for (const LineSet& set : dataset.line_sets) {
      const Eigen::Vector2d u = set.Direction().head<2>(), w = set.Normal().head<2>();
      for (const double o : set.offsets) {
        for (const auto& run : GroundLineRuns(K, pose, o * w, u, options.far))
          DrawIdealPolyline(image, camera, run, kTarget, 1);
      }
    }
    // The horizon: the image of the ground's line at infinity, l = K^-T R^T Z.
    const Eigen::Vector3d horizon =
        camera.KInverse().transpose() * (pose.rotation.transpose() * Eigen::Vector3d::UnitZ());
    if (horizon.head<2>().norm() > 0.0)
      DrawIdealPolyline(image, camera, AcrossTheImage(horizon, camera), kHorizon, thickness);
  }

  // The detections: points by line, each line's fit, each set's vanishing point.
  for (const LineSet& set : dataset.line_sets) {
    std::vector<Eigen::Vector3d> fits;
    for (std::size_t k = 0; k < frame.lines.size(); ++k) {
      const LineObservation& line = frame.lines[k];
      if (line.set != set.name) continue;
      const cv::Scalar colour = kPalette[k % (sizeof kPalette / sizeof kPalette[0])];
      for (const Eigen::Vector2d& p : line.points)
        cv::circle(image, ToCv(p), thickness + 1, colour, -1, cv::LINE_AA);
      if (line.points.size() < 2) continue;
      const std::vector<Eigen::Vector2d> ideal = UndistortPixels(camera, line.points);
      try {
        const Eigen::Vector3d l = FitLineRejectingOutliers(ideal, nullptr, 1.5);
        fits.push_back(l);
        // From the line's first to its last point, and on to the vanishing point's side.
        const Eigen::Vector2d along(-l.y(), l.x());
        double lo = 1e300, hi = -1e300;
        for (const Eigen::Vector2d& p : ideal) {
          lo = std::min(lo, p.dot(along));
          hi = std::max(hi, p.dot(along));
        }
        const Eigen::Vector2d base = -l.z() * l.head<2>() / l.head<2>().squaredNorm();
        std::vector<Eigen::Vector2d> samples;
        for (int s = 0; s <= 32; ++s) samples.push_back(base + (lo + (hi - lo) * s / 32.0) * along);
        DrawIdealPolyline(image, camera, samples, colour, 1);
      } catch (const std::exception&) {
      }
    }
    if (const std::optional<Eigen::Vector3d> ray = internal::VanishingRayOfLines(K, fits);
        ray && fits.size() >= 2) {
      const Eigen::Vector3d v = K * *ray;
      if (std::abs(v.z()) > 1e-9) {
        const Eigen::Vector2d raw = DistortPixel(camera, v.head<2>() / v.z());
        if (Inside(image, raw)) {
          cv::drawMarker(image, ToCv(raw), kHorizon, cv::MARKER_CROSS, 12 * thickness, thickness,
                         cv::LINE_AA);
        }
      }
    }
  }

  // The words.
  char text[256];
  if (frame.rejected || (result && !result->ok)) {
    const int border = std::max(4, image.cols / 200);
    cv::rectangle(image, cv::Rect(0, 0, image.cols, image.rows), kRefused, 2 * border);
    Text(image, frame.id + ": refused", row, kRefused);
    const std::string reason = frame.rejected ? *frame.rejected : result->error;
    const std::size_t width = std::max<std::size_t>(30, image.cols / 12);
    for (const std::string& line : Wrapped(reason, width)) {
      row += line_height;
      Text(image, line, row, kRefused);
    }
  } else if (solved) {
    const GroundPose& p = result->pose;
    std::snprintf(text, sizeof text, "%s: yaw %.3f pitch %.3f roll %.3f deg, height %.4f m",
                  frame.id.c_str(), p.yaw, p.pitch, p.roll, p.height);
    Text(image, text, row, cv::Scalar(255, 255, 255));
    if (result->rms_px) {
      std::snprintf(text, sizeof text, "residual RMS %.2f px", *result->rms_px);
      Text(image, text, row + line_height, cv::Scalar(255, 255, 255));
    }
  } else {
    Text(image, frame.id + ": no pose", row, cv::Scalar(255, 255, 255));
  }
  return image;
}

Eigen::Vector2d BirdsEyePixel(const Eigen::Vector2d& ground, double camera_x,
                              const ViewOptions& o) {
  return {(o.half_width - ground.y()) / o.metres_per_pixel - 0.5,
          (camera_x + o.far - ground.x()) / o.metres_per_pixel - 0.5};
}

cv::Mat BirdsEyeView(const cv::Mat& photo, const CameraIntrinsics& camera, const GroundPose& pose,
                     double camera_x, const std::vector<LineSet>& sets, const ViewOptions& o) {
  o.Check();
  const cv::Mat grey = ToGrey8(photo, "the photo");
  const GroundFromCamera g = GroundFromCamera::FromPose(pose, camera_x);
  const double x0 = g.translation.x();
  const int rows = static_cast<int>(std::lround((o.far - o.near) / o.metres_per_pixel));
  const int cols = static_cast<int>(std::lround(2.0 * o.half_width / o.metres_per_pixel));
  // The map on a grid of every 4th pixel, then interpolated: the ground's image is smooth.
  constexpr int kStep = 4;
  const int coarse_rows = rows / kStep + 2, coarse_cols = cols / kStep + 2;
  std::vector<Eigen::Vector2d> ideal;
  std::vector<bool> seen;
  ideal.reserve(static_cast<std::size_t>(coarse_rows) * coarse_cols);
  const Eigen::Matrix3d K = camera.K();
  for (int r = 0; r < coarse_rows; ++r) {
    for (int c = 0; c < coarse_cols; ++c) {
      const double x = x0 + o.far - (r * kStep + 0.5) * o.metres_per_pixel;
      const double y = o.half_width - (c * kStep + 0.5) * o.metres_per_pixel;
      double depth = 0.0;
      const std::optional<Eigen::Vector2d> p = ProjectGroundPoint(K, g, {x, y}, &depth);
      seen.push_back(p.has_value() && depth > 0.1);
      ideal.push_back(seen.back() ? *p : Eigen::Vector2d(-1e4, -1e4));
    }
  }
  const std::vector<Eigen::Vector2d> raw = DistortPixels(camera, ideal);
  cv::Mat coarse_x(coarse_rows, coarse_cols, CV_32F), coarse_y(coarse_rows, coarse_cols, CV_32F);
  for (int r = 0; r < coarse_rows; ++r) {
    for (int c = 0; c < coarse_cols; ++c) {
      const std::size_t k = static_cast<std::size_t>(r) * coarse_cols + c;
      const bool ok = seen[k] && Inside(grey, raw[k], 2.0 * kStep);
      coarse_x.at<float>(r, c) = ok ? static_cast<float>(raw[k].x()) : -1e4f;
      coarse_y.at<float>(r, c) = ok ? static_cast<float>(raw[k].y()) : -1e4f;
    }
  }
  // Fine pixel (c, r) lies at coarse (c / kStep, r / kStep).
  cv::Mat map_x(rows, cols, CV_32F), map_y(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    const int r0 = r / kStep;
    const float fr = static_cast<float>(r % kStep) / kStep;
    for (int c = 0; c < cols; ++c) {
      const int c0 = c / kStep;
      const float fc = static_cast<float>(c % kStep) / kStep;
      const auto at = [&](const cv::Mat& m) {
        const float a = m.at<float>(r0, c0), b = m.at<float>(r0, c0 + 1);
        const float d = m.at<float>(r0 + 1, c0), e = m.at<float>(r0 + 1, c0 + 1);
        if (a < -1e3f || b < -1e3f || d < -1e3f || e < -1e3f) return -1e4f;
        return (1 - fr) * ((1 - fc) * a + fc * b) + fr * ((1 - fc) * d + fc * e);
      };
      map_x.at<float>(r, c) = at(coarse_x);
      map_y.at<float>(r, c) = at(coarse_y);
    }
  }
  cv::Mat view;
  cv::remap(grey, view, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat colour;
  cv::cvtColor(view, colour, cv::COLOR_GRAY2BGR);
  // The target's lines, dashed (the paint shows between), and a tick every 5 m ahead.
  // Each line's dashes within the view only (clipped first: a pose far from the lines draws
  // none, in the time of any other), on the same 2 m pattern along the line whatever the view.
  const Eigen::Vector2d low(x0 + o.near, -o.half_width), high(x0 + o.far, o.half_width);
  const int max_dashes = static_cast<int>(std::hypot(o.far - o.near, 2.0 * o.half_width) / 2.0) + 2;
  for (const LineSet& set : o.draw_target ? sets : std::vector<LineSet>{}) {
    const Eigen::Vector2d u = set.Direction().head<2>(), w = set.Normal().head<2>();
    for (const double off : set.offsets) {
      const Eigen::Vector2d base = off * w;
      // The line's s within the view's rectangle (slab by slab), a dash's length beyond.
      double s_low = -std::numeric_limits<double>::infinity(), s_high = -s_low;
      for (int axis = 0; axis < 2; ++axis) {
        if (u[axis] == 0.0) {
          if (!(base[axis] >= low[axis] && base[axis] <= high[axis])) s_high = s_low;
          continue;
        }
        const double a = (low[axis] - base[axis]) / u[axis];
        const double b = (high[axis] - base[axis]) / u[axis];
        s_low = std::max(s_low, std::min(a, b));
        s_high = std::min(s_high, std::max(a, b));
      }
      const double first = std::ceil((s_low - 0.5) / 2.0);
      for (int k = 0, n = Count(first * 2.0, s_high, 2.0, max_dashes); k < n; ++k) {
        const double s = (first + k) * 2.0;
        const Eigen::Vector2d a = base + s * u, b = base + (s + 0.5) * u;
        cv::line(colour, ToCv(BirdsEyePixel(a, x0, o)), ToCv(BirdsEyePixel(b, x0, o)),
                 cv::Scalar(0, 200, 255), 1, cv::LINE_AA);
      }
    }
  }
  // The ticks: every 5 m, or every 50, 500 m... where the view holds more than 200 of them.
  const double tick = GridStep(5.0, o.far - o.near);
  const double tick_first = std::ceil(o.near / tick) * tick;
  for (int k = 0, n = Count(tick_first, o.far, tick, kMaxGridLines + 1); k < n; ++k) {
    const double d = tick_first + k * tick;
    const Eigen::Vector2d p = BirdsEyePixel({x0 + d, o.half_width}, x0, o);
    cv::line(colour, ToCv(p), ToCv(p + Eigen::Vector2d(12, 0)), cv::Scalar(255, 255, 255), 1);
    char label[32];
    std::snprintf(label, sizeof label, "%g m", d);
    cv::putText(colour, label, ToCv(p + Eigen::Vector2d(14, 4)), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return colour;
}

namespace {

// Its header checked before it is decoded (kMaxImagePixels), as detect reads it.
cv::Mat ReadPhoto(const std::string& path) { return ReadImageFile(path); }

std::string Png(const cv::Mat& picture, const std::string& what) {
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", picture, png)) throw Error(what + ": cannot encode the PNG");
  return std::string(png.begin(), png.end());
}

}  // namespace

std::string OverlayPng(const std::string& photo, const Dataset& dataset, const Frame& frame,
                       const FrameResult* result, const ViewOptions& options) {
  return Png(DrawOverlay(ReadPhoto(photo), dataset, frame, result, options), photo);
}

std::string BirdsEyePng(const std::string& photo, const CameraIntrinsics& camera,
                        const GroundPose& pose, double camera_x, const std::vector<LineSet>& sets,
                        const ViewOptions& options) {
  return Png(BirdsEyeView(ReadPhoto(photo), camera, pose, camera_x, sets, options), photo);
}

}  // namespace groundcal
