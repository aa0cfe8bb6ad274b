// Painted lines, tape, joints and edges (detect.h): line segments (OpenCV's fast line detector)
// undistorted, the vanishing point of each set by RANSAC over the segments and least squares, the
// edge pixels through it grouped into image lines with their polarity, the lines associated with
// the target's edges by a 1-D projective map from offsets to the pencil (exact under perspective:
// a pencil of lines meets any other line in points that are a projective image of the offsets),
// then each line's edge located at sub-pixel along the raw image's gradient and fitted with the
// consensus fit.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/fast_line_detector.hpp>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "detect_internal.h"
#include "groundcal/line_fit.h"
#include "groundcal/pose.h"
#include "groundcal/projection.h"

namespace groundcal::internal {
namespace {

constexpr double kMinSegmentPx = 12.0;    // shorter segments are texture
constexpr float kSegmentFitPx = 1.414f;   // the fast line detector's fit to an edge chain
constexpr double kCannyThreshold = 50.0;  // its edges (both Canny thresholds)
constexpr double kBentBowPx = 0.6;        // a long group of edge points bowing more bends
constexpr double kSegmentOnLinePx = 1.0;  // a segment's ends within this of a line through v
constexpr double kClusterPx = 2.0;        // edge points of one image line, at the point
constexpr double kMinDistanceFromVanishingPx = 100.0;
constexpr double kAssociationPx = 2.5;  // a predicted edge within this of a cluster
constexpr int kMaxClusters = 28;        // the longest clusters of a set take part

struct Segment {
  Eigen::Vector2d raw_a = Eigen::Vector2d::Zero();  // raw pixels
  Eigen::Vector2d raw_b = Eigen::Vector2d::Zero();
  Eigen::Vector2d a = Eigen::Vector2d::Zero();  // undistorted pixels
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  double length = 0.0;  // undistorted pixels
  int set = -1;
  int cluster = -1;
};

// An image line through a set's vanishing point: segments with one polarity.
struct Cluster {
  double t = 0.0;             // pencil coordinate (length-weighted mean of its segments')
  int polarity = 0;           // brighter towards increasing t: +1, darker: -1
  double length = 0.0;        // edge points
  std::vector<int> segments;  // their indices in the edge pixels
  double tolerance = 0.0;     // in t: kClusterPx at its points (mean)
};

// Homogeneous line through two points.
Eigen::Vector3d LineThrough(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return Eigen::Vector3d(a.x(), a.y(), 1.0).cross(Eigen::Vector3d(b.x(), b.y(), 1.0));
}

// Distance of pixel p to the line through m and the vanishing point v (homogeneous).
double DistanceToLineThrough(const Eigen::Vector2d& m, const Eigen::Vector3d& v,
                             const Eigen::Vector2d& p) {
  const Eigen::Vector3d l = Eigen::Vector3d(m.x(), m.y(), 1.0).cross(v);
  const double n = l.head<2>().norm();
  if (!(n > 0.0)) return std::numeric_limits<double>::infinity();
  return std::abs(l.dot(Eigen::Vector3d(p.x(), p.y(), 1.0))) / n;
}

// A segment points at v when its ends lie within kSegmentOnLinePx (plus 0.3 % of its length: a
// long segment ends on the chord of a slightly curved edge) of the line from its midpoint to v.
bool SegmentThrough(const Segment& s, const Eigen::Vector3d& v) {
  const Eigen::Vector2d m = 0.5 * (s.a + s.b);
  const double tolerance = kSegmentOnLinePx + 0.003 * s.length;
  return DistanceToLineThrough(m, v, s.a) <= tolerance &&
         DistanceToLineThrough(m, v, s.b) <= tolerance;
}

// The vanishing point of the most segment length by RANSAC over pairs of segments, among
// `candidates`, optionally within `max_angle_rad` of a predicted ray; then least squares over
// its segments, twice. Homogeneous, undistorted pixels; nullopt when no pair agrees.
std::optional<Eigen::Vector3d> FindVanishingPoint(const std::vector<Segment>& segments,
                                                  const std::vector<int>& candidates,
                                                  const Eigen::Matrix3d& K,
                                                  const std::optional<Eigen::Vector3d>& predicted,
                                                  double max_angle_rad) {
  if (candidates.size() < 2) return std::nullopt;
  const Eigen::Matrix3d K_inv = K.inverse();
  std::mt19937 random(12345);
  // Draw segments in proportion to their length.
  std::vector<double> weights;
  for (const int c : candidates) weights.push_back(segments[c].length);
  std::discrete_distribution<int> draw(weights.begin(), weights.end());
  double best_support = 0.0;
  std::optional<Eigen::Vector3d> best;
  const int iterations = 400;
  for (int it = 0; it < iterations; ++it) {
    const int p = draw(random), q = draw(random);
    if (p == q) continue;
    const Segment& sp = segments[candidates[p]];
    const Segment& sq = segments[candidates[q]];
    Eigen::Vector3d v = LineThrough(sp.a, sp.b).cross(LineThrough(sq.a, sq.b));
    if (!(v.norm() > 0.0)) continue;
    v.normalize();
    if (predicted) {
      Eigen::Vector3d ray = K_inv * v;
      ray.normalize();
      const double angle = std::acos(std::min(1.0, std::abs(ray.dot(*predicted))));
      if (angle > max_angle_rad) continue;
    }
    double support = 0.0;
    for (const int c : candidates)
      if (SegmentThrough(segments[c], v)) support += segments[c].length;
    if (support > best_support) {
      best_support = support;
      best = v;
    }
  }
  if (!best) return std::nullopt;
  for (int round = 0; round < 2; ++round) {
    std::vector<Eigen::Vector3d> lines;
    for (const int c : candidates)
      if (SegmentThrough(segments[c], *best))
        lines.push_back(LineThrough(segments[c].a, segments[c].b));
    const std::optional<Eigen::Vector3d> ray = VanishingRayOfLines(K, lines);
    if (!ray) break;
    best = (K * *ray).normalized();
  }
  return best;
}

// The pencil of lines through v, coordinated by where they meet a reference line: the line
// through `centre` perpendicular to the direction from v to it (for v at infinity, across v's
// direction).
struct Pencil {
  Eigen::Vector3d v;
  Eigen::Vector2d centre, across;  // reference line: centre + t * across
  std::optional<Eigen::Vector2d> vanishing_pixel;

  // `down`: across the horizon towards the ground. With v in the image plane the reference line
  // is parallel to the horizon, through `c`'s distance below v: every line from v down to the
  // ground meets it on the ground side, so t grows with the angle and has no pole there.
  Pencil(const Eigen::Vector3d& vp, const Eigen::Vector2d& c, const Eigen::Vector2d& down)
      : v(vp), centre(c) {
    if (std::abs(v.z()) * 1e6 > v.head<2>().norm()) {
      vanishing_pixel = Eigen::Vector2d(v.x() / v.z(), v.y() / v.z());
      const Eigen::Vector2d towards = (c - *vanishing_pixel).normalized();
      if (std::abs(towards.dot(down)) >= 0.5) {
        centre = *vanishing_pixel + std::max(50.0, (c - *vanishing_pixel).dot(down)) * down;
        across = Eigen::Vector2d(down.y(), -down.x());
      } else {
        // The pencil lies to one side of v, within 30 deg of the horizon (a set across the
        // view, whose v is far to the side): lines nearly parallel to the horizon would meet
        // it far away, so the reference is across the direction to the lines instead (they
        // span a narrow angle: none is parallel to it).
        across = Eigen::Vector2d(-towards.y(), towards.x());
      }
    } else {
      const Eigen::Vector2d towards = v.head<2>().normalized();
      across = Eigen::Vector2d(-towards.y(), towards.x());
    }
  }
  // Pencil coordinate of the line through v and p.
  double T(const Eigen::Vector2d& p) const {
    const Eigen::Vector3d l = Eigen::Vector3d(p.x(), p.y(), 1.0).cross(v);
    // l . (centre + t across, 1) = 0
    const double denominator = l.head<2>().dot(across);
    if (std::abs(denominator) < 1e-300) return std::numeric_limits<double>::infinity();
    return -(l.head<2>().dot(centre) + l.z()) / denominator;
  }
  Eigen::Vector2d PointAt(double t) const { return centre + t * across; }
  // Pixels at p per unit of t (how far the line moves at p when t moves by one).
  // The direction in which p moves when its line's t grows: `across`, or its opposite where the
  // line meets the reference line beyond v (a line through v more nearly parallel to it).
  Eigen::Vector2d MotionAt(const Eigen::Vector2d& p) const {
    if (!vanishing_pixel) return across;
    const double side = (p - *vanishing_pixel).dot(PointAt(T(p)) - *vanishing_pixel);
    return side >= 0.0 ? across : Eigen::Vector2d(-across);
  }
  double ScaleAt(const Eigen::Vector2d& p) const {
    if (!vanishing_pixel) return 1.0;
    const double at_reference = (PointAt(T(p)) - *vanishing_pixel).norm();
    return at_reference > 0.0 ? (p - *vanishing_pixel).norm() / at_reference : 1.0;
  }
  // The homogeneous line of coordinate t.
  Eigen::Vector3d Line(double t) const {
    const Eigen::Vector2d p = PointAt(t);
    return Eigen::Vector3d(p.x(), p.y(), 1.0).cross(v);
  }
};

// The pixel (undistorted) of the ground point on the middle of the set's lines nearest the point
// three heights ahead of the camera's foot, along its optical axis; nullopt when the camera looks
// straight down or the point is not in front of it.
std::optional<Eigen::Vector2d> PointAheadOnTheLines(const Eigen::Matrix3d& K,
                                                    const GroundFromCamera& pose,
                                                    const LineSet& set) {
  Eigen::Vector2d forward = pose.rotation.col(2).head<2>();
  if (!(forward.norm() > 1e-6)) return std::nullopt;
  forward.normalize();
  const auto [low, high] = std::minmax_element(set.offsets.begin(), set.offsets.end());
  const Eigen::Vector2d w = set.Normal().head<2>();
  Eigen::Vector2d ground =
      pose.translation.head<2>() + 3.0 * std::abs(pose.translation.z()) * forward;
  ground += (0.5 * (*low + *high) - w.dot(ground)) * w;
  return ProjectGroundPoint(K, pose, ground);
}

// 1-D projective map t = (a o + b) / (c o + 1) through three pairs; nullopt when singular.
struct Projective1D {
  double a = 0, b = 0, c = 0;
  double operator()(double o) const { return (a * o + b) / (c * o + 1.0); }
};
std::optional<Projective1D> MapThrough(const double o[3], const double t[3]) {
  // a o + b - c o t = t
  Eigen::Matrix3d A;
  Eigen::Vector3d y;
  for (int k = 0; k < 3; ++k) {
    A.row(k) << o[k], 1.0, -o[k] * t[k];
    y(k) = t[k];
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
  if (!lu.isInvertible()) return std::nullopt;
  const Eigen::Vector3d x = lu.solve(y);
  if (!x.allFinite()) return std::nullopt;
  return Projective1D{x(0), x(1), x(2)};
}

// An edge pixel: a local maximum of the gradient's magnitude along its direction (Sobel on the
// raw image), undistorted.
struct EdgePixel {
  Eigen::Vector2d raw = Eigen::Vector2d::Zero();
  Eigen::Vector2d ideal = Eigen::Vector2d::Zero();     // undistorted pixel
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();  // grey levels per pixel, raw image
};

std::vector<EdgePixel> EdgePixels(const cv::Mat& grey, const CameraIntrinsics& camera,
                                  double min_gradient) {
  cv::Mat gx, gy;
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  std::vector<Eigen::Vector2d> raw;
  std::vector<Eigen::Vector2d> gradients;
  const float threshold = static_cast<float>(min_gradient);
  for (int j = 1; j + 1 < grey.rows; ++j) {
    const float* x0 = gx.ptr<float>(j);
    const float* y0 = gy.ptr<float>(j);
    for (int i = 1; i + 1 < grey.cols; ++i) {
      const float ax = std::abs(x0[i]), ay = std::abs(y0[i]);
      if (ax < threshold && ay < threshold) continue;
      const float m = std::hypot(x0[i], y0[i]);
      if (m < threshold) continue;
      // Neighbours along the gradient, quantised to the nearer axis or diagonal.
      int di = 0, dj = 0;
      if (ax > 2.414f * ay) {
        di = 1;
      } else if (ay > 2.414f * ax) {
        dj = 1;
      } else {
        di = 1;
        dj = (x0[i] > 0) == (y0[i] > 0) ? 1 : -1;
      }
      const auto magnitude = [&](int ii, int jj) {
        return std::hypot(gx.at<float>(jj, ii), gy.at<float>(jj, ii));
      };
      if (m < magnitude(i + di, j + dj) || m <= magnitude(i - di, j - dj)) continue;
      raw.emplace_back(i, j);
      gradients.emplace_back(x0[i], y0[i]);
    }
  }
  const std::vector<Eigen::Vector2d> ideal = UndistortPixels(camera, raw);
  std::vector<EdgePixel> out(raw.size());
  for (std::size_t k = 0; k < raw.size(); ++k) out[k] = {raw[k], ideal[k], gradients[k]};
  return out;
}

}  // namespace

FrameDetection DetectMarkings(const cv::Mat& grey, const CameraIntrinsics& camera,
                              const Target& target, const std::vector<DetectionLineSet>& sets,
                              const DetectOptions& options, const std::optional<GroundPose>& prior,
                              const std::string& id) {
  FrameDetection detection;
  detection.frame.id = id;
  detection.vanishing_rays.resize(sets.size());
  const Eigen::Matrix3d K = camera.K();
  const Eigen::Matrix3d K_inv = camera.KInverse();

  // 1. Segments, undistorted: OpenCV's fast line detector (lines fitted to Canny's edge chains,
  // ximgproc), some 20 times quicker here than cv::createLineSegmentDetector and as good for
  // what segments do: seed the vanishing points and tell the sets apart. Every point measured
  // comes from the edge pixels below.
  std::vector<cv::Vec4f> found;
  cv::ximgproc::createFastLineDetector(static_cast<int>(kMinSegmentPx), kSegmentFitPx,
                                       kCannyThreshold, kCannyThreshold, 3, false)
      ->detect(grey, found);
  std::vector<Segment> segments;
  std::vector<Eigen::Vector2d> ends;
  for (const cv::Vec4f& f : found) {
    const Eigen::Vector2d a(f[0], f[1]), b(f[2], f[3]);
    if ((a - b).norm() < kMinSegmentPx) continue;
    Segment s;
    s.raw_a = a;
    s.raw_b = b;
    segments.push_back(s);
    ends.push_back(a);
    ends.push_back(b);
  }
  const std::vector<Eigen::Vector2d> undistorted = UndistortPixels(camera, ends);
  for (std::size_t k = 0; k < segments.size(); ++k) {
    segments[k].a = undistorted[2 * k];
    segments[k].b = undistorted[2 * k + 1];
    segments[k].length = (segments[k].a - segments[k].b).norm();
  }

  const std::vector<EdgePixel> edges = EdgePixels(grey, camera, options.min_gradient);

  // 2. Vanishing points: predicted from the prior where there is one.
  std::optional<GroundFromCamera> prior_pose;
  if (prior) prior_pose = GroundFromCamera::FromPose(*prior, target.camera_x);
  std::vector<int> free;
  for (std::size_t k = 0; k < segments.size(); ++k) free.push_back(static_cast<int>(k));
  std::vector<std::optional<Eigen::Vector3d>> vanishing(sets.size());
  // Without a prior, sets are taken in order of how nearly they point along X (direction 0 or
  // 180 first): the camera looks roughly along X, and that set's pencil is the steepest.
  std::vector<std::size_t> order(sets.size());
  for (std::size_t s = 0; s < sets.size(); ++s) order[s] = s;
  auto off_axis = [&](std::size_t s) {
    const double a = std::fmod(std::abs(sets[s].set.direction_deg), 180.0);
    return std::min(a, 180.0 - a);
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return off_axis(x) < off_axis(y); });
  std::vector<Eigen::Vector3d> unassigned_vps;
  for (const std::size_t s : order) {
    std::optional<Eigen::Vector3d> predicted;
    if (prior_pose) {
      const Eigen::Vector3d vp = VanishingPoint(K, *prior_pose, sets[s].set.Direction());
      predicted = (K_inv * vp).normalized();
    }
    vanishing[s] = FindVanishingPoint(segments, free, K, predicted, 10.0 * M_PI / 180.0);
    if (!vanishing[s]) continue;
    std::vector<int> rest;
    for (const int c : free) {
      if (SegmentThrough(segments[c], *vanishing[s])) {
        segments[c].set = static_cast<int>(s);
      } else {
        rest.push_back(c);
      }
    }
    free.swap(rest);
  }
  // With two sets and no prior the first VP went to the set nearest X: check that it is the
  // one nearer the image's centre column (else swap).
  if (!prior_pose && sets.size() == 2 && vanishing[0] && vanishing[1]) {
    auto sideways = [&](const Eigen::Vector3d& v) {
      const Eigen::Vector3d r = K_inv * v;
      return std::abs(r.x()) / std::max(std::abs(r.z()), 1e-12);
    };
    const std::size_t first = order[0], second = order[1];
    if (sideways(*vanishing[first]) > sideways(*vanishing[second])) {
      std::swap(vanishing[first], vanishing[second]);
      for (Segment& seg : segments) {
        if (seg.set == static_cast<int>(first)) {
          seg.set = static_cast<int>(second);
        } else if (seg.set == static_cast<int>(second)) {
          seg.set = static_cast<int>(first);
        }
      }
    }
  }

  std::vector<std::string> problems;
  int usable_sets = 0;
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const DetectionLineSet& set = sets[s];
    if (!vanishing[s]) {
      problems.push_back("set " + set.set.name + ": no vanishing point (too few segments)");
      continue;
    }
    std::vector<int> members;
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    double total = 0.0;
    for (std::size_t k = 0; k < segments.size(); ++k) {
      if (segments[k].set != static_cast<int>(s)) continue;
      members.push_back(static_cast<int>(k));
      centroid += segments[k].length * 0.5 * (segments[k].a + segments[k].b);
      total += segments[k].length;
    }
    if (members.size() < 3) {
      problems.push_back("set " + set.set.name +
                         ": fewer than 3 segments through its vanishing point");
      continue;
    }
    centroid /= total;
    // Down the image, across the horizon, towards the segments.
    Eigen::Vector2d down(0.0, 1.0);
    if (prior) {
      const double roll = prior->roll * M_PI / 180.0;
      down = Eigen::Vector2d(-std::sin(roll), std::cos(roll));
    }
    if (std::abs((*vanishing[s]).z()) > 0.0 &&
        (centroid - (*vanishing[s]).head<2>() / (*vanishing[s]).z()).dot(down) < 0.0)
      down = -down;
    // 3. Clusters: edge points (EdgePixels) whose gradient is across the line through v and
    // them, grouped by pencil coordinate and polarity. Twice: the segments' vanishing point
    // smears a line's points over the pencil, so the first pass (4 px) fits a line to each
    // large cluster and takes their least-squares vanishing point for the second (kClusterPx).
    const auto cluster = [&](const Pencil& pencil, double tolerance_px) {
      struct Member {
        double t;
        int polarity;
        double tolerance;  // in t: tolerance_px at the point
        int edge;
      };
      std::vector<Member> list;
      for (std::size_t k = 0; k < edges.size(); ++k) {
        const EdgePixel& e = edges[k];
        const Eigen::Vector3d l = Eigen::Vector3d(e.ideal.x(), e.ideal.y(), 1.0).cross(pencil.v);
        const double ln = l.head<2>().norm();
        if (!(ln > 0.0)) continue;
        // The gradient must be across the line (within ~10 deg).
        if (std::abs((l.head<2>() / ln).dot(e.gradient)) < 0.985 * e.gradient.norm()) continue;
        // Below the horizon (through v, level in the image or turned by the prior's roll) on
        // the segments' side, and at least kMinDistanceFromVanishingPx from v, where a point's
        // pixel of error is a wide angle of the pencil.
        if (pencil.vanishing_pixel) {
          const Eigen::Vector2d r = e.ideal - *pencil.vanishing_pixel;
          if (r.dot(down) < kHorizonMarginPx || r.norm() < kMinDistanceFromVanishingPx) continue;
        }
        const double t = pencil.T(e.ideal);
        const double scale = pencil.ScaleAt(e.ideal);
        if (!std::isfinite(t) || !(scale > 0.0)) continue;
        list.push_back({t, e.gradient.dot(pencil.MotionAt(e.ideal)) > 0.0 ? 1 : -1,
                        tolerance_px / scale, static_cast<int>(k)});
      }
      std::sort(list.begin(), list.end(),
                [](const Member& x, const Member& y) { return x.t < y.t; });
      std::vector<Cluster> clusters;
      for (int polarity : {1, -1}) {
        Cluster current{0.0, polarity, 0.0, {}};
        double tolerance_sum = 0.0;
        const auto close = [&] {
          current.tolerance = tolerance_sum / current.length * (kClusterPx / tolerance_px);
          if (current.length >= options.min_points_per_line) clusters.push_back(current);
          current = Cluster{0.0, polarity, 0.0, {}};
          tolerance_sum = 0.0;
        };
        for (const Member& m : list) {
          if (m.polarity != polarity) continue;
          if (current.length > 0.0 && m.t - current.t > m.tolerance) close();
          current.t = (current.t * current.length + m.t) / (current.length + 1.0);
          current.length += 1.0;
          current.segments.push_back(m.edge);
          tolerance_sum += m.tolerance;
        }
        if (current.length > 0.0) close();
      }
      return clusters;
    };
    // The pencil's reference: with a prior, the prior's image of a ground point ahead on the
    // middle of the target's lines. The segments' centroid can lie far to one side (a verge,
    // rails: KITTI's), and the reference across the direction to it then put the lines on the
    // other side of v near its pole, out of order.
    Eigen::Vector2d reference_point = centroid;
    if (prior_pose) {
      if (const std::optional<Eigen::Vector2d> p = PointAheadOnTheLines(K, *prior_pose, set.set))
        reference_point = *p;
    }
    Pencil pencil(*vanishing[s], reference_point, down);
    // Long groups of edge points that bend (more than a tenth of their points beyond 1 px of
    // their consensus line, or bowing more than kBentBowPx from it; a straight marking's keep
    // all, and bow 0.4 px at most), for the reason a frame is refused. The 4 px pass runs twice:
    // the segments' vanishing point can be tens of pixels off, and the first pass's lines bring
    // it near enough for the second's to settle it.
    int bent_groups = 0;
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<Eigen::Vector3d> lines;
      for (const Cluster& c : cluster(pencil, 4.0)) {
        if (c.length < 3 * options.min_points_per_line) continue;
        std::vector<Eigen::Vector2d> points;
        for (const int k : c.segments) points.push_back(edges[k].ideal);
        int kept = 0;
        try {
          const Eigen::Vector3d l = FitLineRejectingOutliers(points, nullptr, 1.0, &kept);
          if (kept >= 0.7 * points.size()) lines.push_back(l);
          if (pass == 0 && points.size() >= 100 &&
              (kept < 0.9 * points.size() || BowPx(points, l) > kBentBowPx))
            ++bent_groups;
        } catch (const std::exception&) {
        }
      }
      const std::optional<Eigen::Vector3d> ray = VanishingRayOfLines(K, lines);
      if (lines.size() >= 2 && ray) {
        vanishing[s] = (K * *ray).normalized();
        pencil = Pencil(*vanishing[s], reference_point, down);
      }
    }
    std::vector<Cluster> clusters = cluster(pencil, kClusterPx);
    // A shallow line's points spread over the pencil (a pixel near v is a wide angle), so the
    // sweep can cut one line in pieces: neighbours in t of one polarity whose points one line
    // fits (80 % within 1 px) are merged.
    {
      std::stable_sort(clusters.begin(), clusters.end(), [](const Cluster& x, const Cluster& y) {
        return x.polarity != y.polarity ? x.polarity > y.polarity : x.t < y.t;
      });
      std::vector<Cluster> merged;
      for (Cluster& c : clusters) {
        if (!merged.empty() && merged.back().polarity == c.polarity) {
          Cluster& last = merged.back();
          std::vector<Eigen::Vector2d> points;
          for (const int k : last.segments) points.push_back(edges[k].ideal);
          for (const int k : c.segments) points.push_back(edges[k].ideal);
          // Each piece 80 % within 1 px of the union's consensus line.
          bool one_line = false;
          try {
            const Eigen::Vector3d l = FitLineRejectingOutliers(points, nullptr, 1.0);
            std::size_t in_last = 0, in_c = 0;
            for (std::size_t k = 0; k < points.size(); ++k) {
              if (std::abs(SignedDistanceToLine(l, points[k])) > 1.0) continue;
              (k < last.segments.size() ? in_last : in_c) += 1;
            }
            one_line = in_last >= 0.8 * last.segments.size() && in_c >= 0.8 * c.segments.size();
          } catch (const std::exception&) {
          }
          if (one_line) {
            last.t = (last.t * last.length + c.t * c.length) / (last.length + c.length);
            last.tolerance = std::max(last.tolerance, c.tolerance);
            last.length += c.length;
            last.segments.insert(last.segments.end(), c.segments.begin(), c.segments.end());
            continue;
          }
        }
        merged.push_back(std::move(c));
      }
      clusters.swap(merged);
    }
    // 4. Association: detection lines sorted by offset; maps offset -> t through three pairs of
    // near-consecutive clusters and lines, both orientations; the map that predicts the most
    // lines (then the most segment length) wins. A prior decides between maps that match
    // alike; without one, two maps that match alike with different lines make the set
    // ambiguous.
    const std::size_t n = set.lines.size();
    std::vector<std::size_t> by_offset(n);
    for (std::size_t k = 0; k < n; ++k) by_offset[k] = k;
    std::sort(by_offset.begin(), by_offset.end(), [&](std::size_t x, std::size_t y) {
      return set.set.offsets[x] < set.set.offsets[y];
    });
    // A target line's centre offset.
    const TargetLineSet* target_set = nullptr;
    for (const TargetLineSet& t : target.line_sets)
      if (t.set.name == set.set.name) target_set = &t;
    const auto target_set_offset = [&](std::size_t tl) { return target_set->set.offsets[tl]; };
    // Where a pose puts the ground line of an offset on the reference line (NaN: nowhere).
    const Eigen::Vector3d reference = LineThrough(pencil.PointAt(0.0), pencil.PointAt(1.0));
    const auto t_of = [&](const GroundFromCamera& pose, double offset) {
      try {
        const Eigen::Vector3d x =
            ImageOfGroundLine(K, pose, set.set.Direction(), offset).cross(reference);
        if (std::abs(x.z()) > 1e-12)
          return (Eigen::Vector2d(x.x() / x.z(), x.y() / x.z()) - pencil.centre).dot(pencil.across);
      } catch (const std::exception&) {
      }
      return std::numeric_limits<double>::quiet_NaN();
    };
    std::vector<double> prior_t(n, std::numeric_limits<double>::quiet_NaN());
    if (prior_pose) {
      for (std::size_t k = 0; k < n; ++k)
        prior_t[k] = t_of(*prior_pose, set.set.offsets[by_offset[k]]);
    }
    // With a prior, clusters beyond the lines it predicts by more than half their span are left
    // out before the longest are taken: a verge's or rails' long edges beside the road would
    // crowd the target's lines out. (A guess tens of percent off moves the lines less.)
    if (prior_pose) {
      double low = std::numeric_limits<double>::infinity(), high = -low;
      for (const double t : prior_t) {
        if (!std::isfinite(t)) continue;
        low = std::min(low, t);
        high = std::max(high, t);
      }
      if (high > low) {
        const double margin = 0.5 * (high - low);
        clusters.erase(std::remove_if(clusters.begin(), clusters.end(),
                                      [&](const Cluster& c) {
                                        return c.t < low - margin || c.t > high + margin;
                                      }),
                       clusters.end());
      }
    }
    // The longest clusters, back in pencil order.
    std::sort(clusters.begin(), clusters.end(),
              [](const Cluster& x, const Cluster& y) { return x.length > y.length; });
    if (clusters.size() > static_cast<std::size_t>(kMaxClusters)) clusters.resize(kMaxClusters);
    std::sort(clusters.begin(), clusters.end(),
              [](const Cluster& x, const Cluster& y) { return x.t < y.t; });
    // The order of the lines across the image: the prior's, or, without one, that of a camera
    // looking along +X (|yaw| < 90 deg, level): a symmetric pattern matches its mirror image
    // as well, which is the camera turned round.
    std::vector<int> orientations = {1, -1};
    {
      GroundPose nominal;
      nominal.pitch = -20.0;
      nominal.height = 1.0;
      const GroundFromCamera pose =
          prior_pose ? *prior_pose : GroundFromCamera::FromPose(nominal, target.camera_x);
      const double low = t_of(pose, set.set.offsets[by_offset.front()]);
      const double high = t_of(pose, set.set.offsets[by_offset.back()]);
      if (std::isfinite(low) && std::isfinite(high) && low != high)
        orientations = {high > low ? 1 : -1};
    }
    // Features: a marking's two edges (neighbours of opposite polarity much closer to each
    // other than to the clusters around them) or a single edge. The map is searched on the
    // target's lines (centre offsets) and the features' centres: three of each, in order, over
    // every triple (a map through two edges of one marking extrapolates badly), refined by least
    // squares over what it matches.
    struct Feature {
      double t;
      double tolerance;   // in t
      int first, second;  // clusters (second -1: a single edge)
      int polarity;       // a pair: +1 brighter inside, -1 darker; a single: its edge's
    };
    std::vector<Feature> features;
    for (std::size_t c = 0; c < clusters.size(); ++c) {
      const Cluster& a = clusters[c];
      if (c + 1 < clusters.size()) {
        const Cluster& b = clusters[c + 1];
        const double gap = b.t - a.t;
        const double before = c > 0 ? a.t - clusters[c - 1].t : 1e300;
        const double after = c + 2 < clusters.size() ? clusters[c + 2].t - b.t : 1e300;
        if (a.polarity != b.polarity && gap < 0.35 * std::min(before, after)) {
          features.push_back({0.5 * (a.t + b.t), std::max(a.tolerance, b.tolerance) + 0.5 * gap,
                              static_cast<int>(c), static_cast<int>(c + 1), a.polarity});
          ++c;
          continue;
        }
      }
      features.push_back({a.t, a.tolerance, static_cast<int>(c), -1, a.polarity});
    }
    // The target's lines (centre offsets), sorted, with what each may match.
    struct Mark {
      double offset;
      bool marking;  // a painted marking of width > 0: a pair, or one of its edges
      int inside;    // +1 bright, -1 dark
      double width;  // m
      bool thin;     // a thin line (w = 0, not an edge): a pair of any width, or a single edge
    };
    std::vector<Mark> marks;
    std::vector<std::size_t> target_lines;
    for (const DetectionLine& line : set.lines)
      if (std::find(target_lines.begin(), target_lines.end(), line.target_line) ==
          target_lines.end())
        target_lines.push_back(line.target_line);
    std::sort(target_lines.begin(), target_lines.end(), [&](std::size_t x, std::size_t y) {
      return target_set_offset(x) < target_set_offset(y);
    });
    for (const std::size_t tl : target_lines) {
      const DetectionLine* first = nullptr;
      for (const DetectionLine& line : set.lines)
        if (line.target_line == tl) {
          first = &line;
          break;
        }
      marks.push_back({target_set_offset(tl), first->side != EdgeSide::kLine,
                       first->kind.marking == Marking::kDark ? -1 : 1, first->kind.marking_width,
                       IsThinLine(*first)});
    }
    const std::size_t nm = marks.size(), nf = features.size();
    const auto compatible = [&](const Mark& mark, const Feature& f) {
      // A pair is a marking, or a thin line that the image resolves (a joint 2 px wide), of its
      // brightness.
      if (f.second >= 0) return (mark.marking || mark.thin) && f.polarity == mark.inside;
      // A single edge is an edge line or a thin line, not half a marking: an obstacle's or a
      // curb's long edge through v passes for one edge of a hidden marking all too well.
      return !mark.marking;
    };
    // The prior's word on a map: where it puts the camera across the lines. The ground line of
    // the set through the camera's foot point has the offset w . c (c the centre, w the set's
    // normal) and its image is the line through v and the nadir; a map puts it at
    // map^-1(t_nadir). A rough guess of the mount (degrees, a tenth of the height off) tells a
    // pattern shifted by a line apart by this alone, where the lines' own predicted positions,
    // scaled by the guessed pitch and height, do not.
    double t_nadir = std::numeric_limits<double>::quiet_NaN();
    double prior_foot = 0.0;
    if (prior_pose) {
      // The line through v and the nadir, homogeneous: the nadir is a point at infinity for a
      // level camera (KITTI's), where its pixel would not exist.
      const Eigen::Vector3d nadir =
          K * (prior_pose->rotation.transpose() * Eigen::Vector3d(0, 0, -1));
      const Eigen::Vector3d x = pencil.v.cross(nadir).cross(reference);
      if (std::abs(x.z()) > 1e-12 * x.head<2>().norm()) {
        t_nadir =
            (Eigen::Vector2d(x.x() / x.z(), x.y() / x.z()) - pencil.centre).dot(pencil.across);
      }
      prior_foot = set.set.Normal().dot(prior_pose->translation);
    }
    struct MarkAssociation {
      int matched = 0;
      double prior_error = 0.0;
      double residual = 0.0;
      std::vector<int> feature_of_mark;
    };
    const auto score = [&](const Projective1D& map) {
      MarkAssociation a;
      a.feature_of_mark.assign(nm, -1);
      std::vector<bool> used(nf, false);
      for (std::size_t k = 0; k < nm; ++k) {
        const double predicted = map(marks[k].offset);
        int nearest = -1;
        double distance = std::numeric_limits<double>::infinity();
        for (std::size_t f = 0; f < nf; ++f) {
          if (used[f] || !compatible(marks[k], features[f])) continue;
          double d = std::abs(features[f].t - predicted);
          bool within = d <= kAssociationPx / kClusterPx * features[f].tolerance;
          if (within && features[f].second >= 0 && marks[k].marking) {
            // A pair's edges where the map puts the marking's: its width checks the scale of
            // the map (an obstacle's or a shadow's pair of edges is seldom a marking's width).
            const double lower = map(marks[k].offset - 0.5 * marks[k].width);
            const double upper = map(marks[k].offset + 0.5 * marks[k].width);
            const Cluster& a = clusters[features[f].first];
            const Cluster& b = clusters[features[f].second];
            const double first = std::min(lower, upper), second = std::max(lower, upper);
            const double da = std::abs(a.t - first), db = std::abs(b.t - second);
            within = da <= kAssociationPx / kClusterPx * a.tolerance &&
                     db <= kAssociationPx / kClusterPx * b.tolerance;
            d = std::max(d, std::max(da, db));
          }
          if (within && d < distance) {
            distance = d;
            nearest = static_cast<int>(f);
          }
        }
        if (nearest < 0) continue;
        used[nearest] = true;
        a.feature_of_mark[k] = nearest;
        ++a.matched;
        a.residual += distance / features[nearest].tolerance;
      }
      if (std::isfinite(t_nadir)) {
        // o = (t - b) / (a - c t)
        const double denominator = map.a - map.c * t_nadir;
        a.prior_error = std::abs(denominator) > 1e-300
                            ? std::abs((t_nadir - map.b) / denominator - prior_foot)
                            : std::numeric_limits<double>::infinity();
        if (!std::isfinite(a.prior_error)) a.prior_error = std::numeric_limits<double>::max();
      }
      return a;
    };
    // Least squares of t (c o + 1) = a o + b over the matched marks.
    const auto refit = [&](const MarkAssociation& a) -> std::optional<Projective1D> {
      Eigen::MatrixXd A(a.matched, 3);
      Eigen::VectorXd y(a.matched);
      int row = 0;
      for (std::size_t k = 0; k < nm; ++k) {
        if (a.feature_of_mark[k] < 0) continue;
        const double o = marks[k].offset, t = features[a.feature_of_mark[k]].t;
        const double w = 1.0 / features[a.feature_of_mark[k]].tolerance;
        A.row(row) << w * o, w, -w * o * t;
        y(row) = w * t;
        ++row;
      }
      const Eigen::Vector3d x = A.colPivHouseholderQr().solve(y);
      if (!x.allFinite()) return std::nullopt;
      return Projective1D{x(0), x(1), x(2)};
    };
    const double o_min = marks.front().offset, o_max = marks.back().offset;
    std::vector<MarkAssociation> top;  // the maps that match the most marks
    auto better = [&](const MarkAssociation& x, const MarkAssociation& y) {
      if (x.matched != y.matched) return x.matched > y.matched;
      if (prior_pose && std::abs(x.prior_error - y.prior_error) > 1e-9)
        return x.prior_error < y.prior_error;
      return x.residual < y.residual;
    };
    for (std::size_t i = 0; i < nf; ++i)
      for (std::size_t j = i + 1; j < nf; ++j)
        for (std::size_t k = j + 1; k < nf; ++k)
          for (const int orientation : orientations)
            for (std::size_t p = 0; p < nm; ++p)
              for (std::size_t q = p + 1; q < nm; ++q)
                for (std::size_t r = q + 1; r < nm; ++r) {
                  const std::size_t lp = orientation > 0 ? p : r, lr = orientation > 0 ? r : p;
                  if (!compatible(marks[lp], features[i]) || !compatible(marks[q], features[j]) ||
                      !compatible(marks[lr], features[k]))
                    continue;
                  const double o[3] = {marks[lp].offset, marks[q].offset, marks[lr].offset};
                  const double t[3] = {features[i].t, features[j].t, features[k].t};
                  std::optional<Projective1D> map = MapThrough(o, t);
                  if (!map || (map->c * o_min + 1.0) * (map->c * o_max + 1.0) <= 0.0) continue;
                  MarkAssociation a = score(*map);
                  if (a.matched < 3) continue;
                  for (int round = 0; round < 2 && a.matched > 3; ++round) {
                    const std::optional<Projective1D> fit = refit(a);
                    if (!fit || (fit->c * o_min + 1.0) * (fit->c * o_max + 1.0) <= 0.0) break;
                    MarkAssociation b = score(*fit);
                    if (b.matched < a.matched) break;
                    a = std::move(b);
                  }
                  if (!top.empty() && a.matched < top.front().matched) continue;
                  if (!top.empty() && a.matched > top.front().matched) top.clear();
                  bool seen = false;
                  for (const MarkAssociation& x : top)
                    seen = seen || x.feature_of_mark == a.feature_of_mark;
                  if (!seen) top.push_back(std::move(a));
                }
    if (top.empty()) {
      std::string problem = "set " + set.set.name + ": fewer than 3 of its lines found";
      if (bent_groups >= 2) {
        problem += " (" + std::to_string(bent_groups) +
                   " long groups of edge points through its vanishing point bend: a curve?)";
      }
      problems.push_back(problem);
      continue;
    }
    MarkAssociation chosen = top.front();
    for (const MarkAssociation& x : top)
      if (better(x, chosen)) chosen = x;
    // Another map as good that puts a feature of the chosen one on another line: the pattern
    // repeats (equal spacing with a line hidden), and only a prior tells the maps apart.
    bool ambiguous = false;
    for (const MarkAssociation& x : top) {
      for (std::size_t k = 0; k < nm && !ambiguous; ++k) {
        const int f = chosen.feature_of_mark[k];
        if (f < 0) continue;
        for (std::size_t other = 0; other < nm; ++other)
          if (other != k && x.feature_of_mark[other] == f) ambiguous = true;
      }
    }
    if (!prior_pose && ambiguous) {
      problems.push_back("set " + set.set.name +
                         ": the lines match the target in more than one way (give a mount_guess)");
      continue;
    }
    // Marks back to detection lines (in offset order): a pair's edges in t order are the
    // marking's lower and upper edges (reversed when offsets fall along t); a single edge of a
    // marking is the edge its polarity says.
    const int orientation = orientations.size() == 1 ? orientations.front() : 1;
    // Per detection line (offset order): its pencil coordinate and the sign of what the scan
    // looks for (an edge's polarity along t; a marking's centre: +1 bright ridge, -1 dark).
    std::vector<double> line_t(n, std::numeric_limits<double>::quiet_NaN());
    std::vector<int> line_polarity(n, 0);
    for (std::size_t k = 0; k < nm; ++k) {
      const int f = chosen.feature_of_mark[k];
      if (f < 0) continue;
      const Feature& feature = features[f];
      for (std::size_t line = 0; line < n; ++line) {
        const DetectionLine& d = set.lines[by_offset[line]];
        if (d.target_line != target_lines[k]) continue;
        const bool centre = MeasuredAsRidge(d);  // a marking's centre, a thin line
        if (feature.second >= 0) {
          if (centre) {
            line_t[line] = feature.t;
            line_polarity[line] = feature.polarity;
            continue;
          }
          const bool lower_first = orientation > 0;
          const int cluster =
              (d.side == EdgeSide::kLower) == lower_first ? feature.first : feature.second;
          line_t[line] = clusters[cluster].t;
          line_polarity[line] = clusters[cluster].polarity;
        } else if (IsThinLine(d)) {
          // A thin line seen as one edge (its other edge within the blur): its ridge.
          line_t[line] = clusters[feature.first].t;
          line_polarity[line] = d.kind.marking == Marking::kDark ? -1 : 1;
        } else if (!centre) {
          const int expected = ExpectedPolarity(d) * orientation;
          if (expected == 0 || expected == clusters[feature.first].polarity) {
            line_t[line] = clusters[feature.first].t;
            line_polarity[line] = clusters[feature.first].polarity;
          }
        }
      }
    }
    // 5. Sub-pixel edges (and narrow markings' centres) of every associated line, and its
    // consensus fit.
    std::vector<Eigen::Vector3d> image_lines(n);
    std::vector<int> associated;
    for (std::size_t line = 0; line < n; ++line) {
      if (!std::isfinite(line_t[line])) continue;
      try {
        image_lines[line] = NormalizeLine(pencil.Line(line_t[line]));
      } catch (const std::exception&) {
        continue;
      }
      associated.push_back(static_cast<int>(line));
      // For the debug output: the set's segments on this line.
      for (Segment& seg : segments) {
        if (seg.set == static_cast<int>(s) &&
            std::abs(SignedDistanceToLine(image_lines[line], 0.5 * (seg.a + seg.b))) <= 2.0)
          seg.cluster = static_cast<int>(by_offset[line]);
      }
    }
    std::vector<Eigen::Vector3d> fitted;
    int lines_used = 0;
    // Edges first: a marking's centre is measured only when neither of its edges could be (a
    // marking that is narrow in the whole image: far tape, a thin joint seen from afar).
    std::stable_sort(associated.begin(), associated.end(), [&](int x, int y) {
      const auto is_centre = [&](int line) {
        const DetectionLine& d = set.lines[by_offset[line]];
        return MeasuredAsRidge(d);
      };
      return !is_centre(x) && is_centre(y);
    });
    std::vector<bool> edge_found(target_set->set.offsets.size(), false);
    for (const int line : associated) {
      const DetectionLine& dl = set.lines[by_offset[line]];
      const bool centre = MeasuredAsRidge(dl);
      if (centre && edge_found[dl.target_line]) continue;
      // The other lines bound the scan's window; a marking's centre is no bound for its edges,
      // and its edges are, for the centre, where the ridge is looked for (`partners`).
      std::vector<Eigen::Vector3d> neighbours, partners;
      for (const int other : associated) {
        if (other == line) continue;
        const DetectionLine& od = set.lines[by_offset[other]];
        const bool sibling = od.target_line == dl.target_line;
        const bool other_centre = MeasuredAsRidge(od);
        if (sibling && centre) {
          partners.push_back(image_lines[other]);
        } else if (!(sibling && other_centre)) {
          neighbours.push_back(image_lines[other]);
        }
      }
      // A thin line's ridge is looked for all along it: its two edges are one line.
      if (IsThinLine(dl)) partners = {image_lines[line], image_lines[line]};
      const auto extent =
          ScanExtent(image_lines[line], pencil.vanishing_pixel, camera, down, kHorizonMarginPx);
      if (!extent) continue;
      // The sign along the scan: +1 when brighter towards increasing i (rows) or j (columns).
      const Eigen::Vector3d& l = image_lines[line];
      const bool along_rows = std::abs(l.x()) >= std::abs(l.y());
      Eigen::Vector2d normal = l.head<2>().normalized();
      if (normal.dot(pencil.MotionAt(0.5 * (extent->first + extent->second))) < 0.0)
        normal = -normal;
      const double along = along_rows ? normal.x() : normal.y();
      const int sign = centre ? line_polarity[line] : (along >= 0 ? 1 : -1) * line_polarity[line];
      const std::optional<FittedEdge> edge =
          FitEdge(camera,
                  EdgePoints(grey, camera, l, sign, neighbours, centre ? &partners : nullptr,
                             extent->first, extent->second, options.min_gradient),
                  options);
      if (!edge) continue;
      const std::size_t target_index = by_offset[line];
      const std::string name = set.set.name + "[" + std::to_string(target_index) + "]";
      if (const std::optional<std::string> bent = NotStraight(*edge, name, options)) {
        problems.push_back(*bent);
        lines_used = -1000;
        break;
      }
      LineObservation observation;
      observation.set = set.set.name;
      observation.index = static_cast<int>(target_index);
      observation.points = edge->inliers;
      detection.frame.lines.push_back(std::move(observation));
      if (!centre) edge_found[dl.target_line] = true;
      fitted.push_back(edge->line);
      ++lines_used;
    }
    // Three of the target's lines (a marking's edges are one of them): two markings' four
    // edges leave roll and height to the marking width alone.
    std::set<std::size_t> targets_seen;
    for (const LineObservation& o : detection.frame.lines)
      if (o.set == set.set.name) targets_seen.insert(set.lines[o.index].target_line);
    if (lines_used >= 3 && targets_seen.size() >= 3) {
      ++usable_sets;
      detection.vanishing_rays[s] = VanishingRayOfLines(K, fitted);
    } else if (lines_used >= 0) {
      problems.push_back("set " + set.set.name + ": " + std::to_string(targets_seen.size()) +
                         " of its lines found with enough edge points (3 are needed)");
    }
  }
  // Debug: every segment, with its set and line.
  for (const Segment& seg : segments) {
    detection.segments.push_back({seg.raw_a, seg.raw_b, seg.set, seg.cluster});
  }
  // A curved line refuses the frame; otherwise a frame with one usable set is used.
  bool curved = false;
  for (const std::string& p : problems)
    curved = curved || p.find("not straight") != std::string::npos;
  if (curved || usable_sets == 0) {
    std::string reason;
    for (const std::string& p : problems) reason += (reason.empty() ? "" : "; ") + p;
    if (reason.empty()) reason = "no line set found";
    detection.frame.rejected = reason;
  }
  return detection;
}

}  // namespace groundcal::internal
