// The band search (detect_internal.h): a frame's lines looked for only near where the previous
// frame's pose puts them. No segments, no vanishing point search, no association: each line of
// the previous frame is scanned in a band around its predicted image, fitted, scanned again
// within the usual window around that fit and fitted again.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <exception>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "detect_internal.h"
#include "groundcal/pose.h"
#include "groundcal/projection.h"

namespace groundcal::internal {
namespace {

// Half-width of the first scan around a predicted line: how far a line may move in the image
// between two frames (a pitch of 0.5 deg at f = 1000 px is 9 px).
constexpr double kBandPx = 12.0;
// Half-width of the second scan, around the first fit: the markings detector's window.
constexpr double kWindowPx = 3.0;
// The narrowest window (half-width) where lines come close: a marking's edges 3 px apart.
constexpr double kMinWindowPx = 1.0;

int Sign(double x) { return x >= 0.0 ? 1 : -1; }

}  // namespace

std::optional<FrameDetection> DetectInBands(const cv::Mat& grey, const CameraIntrinsics& camera,
                                            const Target& target,
                                            const std::vector<DetectionLineSet>& sets,
                                            const DetectOptions& options, const Frame& previous,
                                            const GroundPose& previous_pose,
                                            const std::string& id) {
  const Eigen::Matrix3d K = camera.K();
  const GroundFromCamera pose = GroundFromCamera::FromPose(previous_pose, target.camera_x);
  // The horizon: the pixels whose ray is level, l = K^-T m with m the ground's up in the camera
  // frame; the ground lies where l . (i, j, 1) < 0.
  const Eigen::Vector3d up = pose.rotation.transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d horizon = camera.KInverse().transpose() * up;
  if (!(horizon.head<2>().norm() > 0.0)) return std::nullopt;  // looking straight down
  const Eigen::Vector2d down = -horizon.head<2>().normalized();

  FrameDetection detection;
  detection.frame.id = id;
  detection.band_search = true;
  detection.vanishing_rays.resize(sets.size());
  std::size_t found = 0;
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const DetectionLineSet& set = sets[s];
    std::vector<int> indices;
    for (const LineObservation& o : previous.lines) {
      if (o.set != set.set.name) continue;
      if (o.index < 0 || static_cast<std::size_t>(o.index) >= set.lines.size()) return std::nullopt;
      indices.push_back(o.index);
    }
    if (indices.empty()) continue;
    const Eigen::Vector3d direction = set.set.Direction();
    const Eigen::Vector3d v = VanishingPoint(K, pose, direction);
    std::optional<Eigen::Vector2d> vanishing_pixel;
    if (std::abs(v.z()) * 1e6 > v.head<2>().norm()) vanishing_pixel = v.head<2>() / v.z();
    // Where the previous pose puts each line of the set (`image_of`), and each line of the
    // previous frame 1 cm further along the offsets (`beyond`: which side of it is `inside`).
    std::vector<Eigen::Vector3d> image_of, predicted, beyond;
    try {
      for (const double offset : set.set.offsets)
        image_of.push_back(ImageOfGroundLine(K, pose, direction, offset));
      for (const int index : indices) {
        const double offset = set.set.offsets[static_cast<std::size_t>(index)];
        predicted.push_back(image_of[static_cast<std::size_t>(index)]);
        beyond.push_back(ImageOfGroundLine(K, pose, direction, offset + 0.01));
      }
    } catch (const std::exception&) {
      return std::nullopt;
    }
    const auto is_centre = [&](std::size_t j) {
      return set.lines[j].side == EdgeSide::kLine && set.lines[j].kind.marking_width > 0.0;
    };
    // What bounds a line's window: every other edge of the set where the pose puts it (or, in the
    // second pass, where the first found it), those the previous frame did not see included (a
    // marking next to a road's edge bounds the edge's band). A marking's centre bounds nothing (its
    // edges do), nor do its edges bound it; in the first pass a marking's other edge does not
    // bound its edge either: its step has the other sign, and the band would close where the
    // marking is narrow.
    std::vector<std::optional<Eigen::Vector3d>> found_at(set.lines.size());
    const auto neighbours_of = [&](std::size_t k, bool second_pass) {
      const std::size_t self = static_cast<std::size_t>(indices[k]);
      std::vector<Eigen::Vector3d> neighbours;
      for (std::size_t j = 0; j < set.lines.size(); ++j) {
        if (j == self || is_centre(j)) continue;
        const bool sibling = set.lines[j].target_line == set.lines[self].target_line;
        if (sibling && (!second_pass || is_centre(self))) continue;
        neighbours.push_back(second_pass && found_at[j] ? *found_at[j] : image_of[j]);
      }
      return neighbours;
    };
    // A marking's centre is looked for where its edges, as the pose puts them, are less than
    // 4 px apart (`partners`, EdgePoints); a thin line's all along it (its edges are one line).
    std::vector<std::vector<Eigen::Vector3d>> partners(indices.size());
    for (std::size_t k = 0; k < indices.size(); ++k) {
      const std::size_t self = static_cast<std::size_t>(indices[k]);
      if (IsThinLine(set.lines[self])) partners[k] = {image_of[self], image_of[self]};
      if (!is_centre(self)) continue;
      for (std::size_t j = 0; j < set.lines.size(); ++j)
        if (j != self && set.lines[j].target_line == set.lines[self].target_line)
          partners[k].push_back(image_of[j]);
    }
    const auto scan = [&](std::size_t k, const Eigen::Vector3d& around, int sign,
                          const std::vector<Eigen::Vector3d>& neighbours, double half_width_px,
                          double min_half_width_px) -> std::optional<FittedEdge> {
      const DetectionLine& line = set.lines[static_cast<std::size_t>(indices[k])];
      const bool centre = MeasuredAsRidge(line);  // a marking's centre, a thin line
      const auto span = ScanExtent(around, vanishing_pixel, camera, down, kHorizonMarginPx);
      if (!span) return std::nullopt;
      return FitEdge(camera,
                     EdgePoints(grey, camera, around, sign, neighbours,
                                centre ? &partners[k] : nullptr, span->first, span->second,
                                options.min_gradient, half_width_px, min_half_width_px),
                     options);
    };
    // First pass: each line in its band around the prediction; the sign of its step along the
    // scan from the target (the one with more points where the target leaves it open).
    std::vector<Eigen::Vector3d> first(indices.size());
    std::vector<int> sign_of(indices.size(), 0);
    for (std::size_t k = 0; k < indices.size(); ++k) {
      const DetectionLine& line = set.lines[static_cast<std::size_t>(indices[k])];
      const bool centre = MeasuredAsRidge(line);  // a marking's centre, a thin line
      const auto extent = ScanExtent(predicted[k], vanishing_pixel, camera, down, kHorizonMarginPx);
      if (!extent) return std::nullopt;
      // The sign along the scan of a step up in grey level towards increasing offsets.
      const Eigen::Vector2d middle = 0.5 * (extent->first + extent->second);
      const Eigen::Vector3d& b = beyond[k];
      const Eigen::Vector2d on_beyond =
          middle - SignedDistanceToLine(b, middle) * b.head<2>() / b.head<2>().squaredNorm();
      const bool along_rows = std::abs(predicted[k].x()) >= std::abs(predicted[k].y());
      const double normal_along_scan = along_rows ? predicted[k].x() : predicted[k].y();
      const int increasing_offset =
          Sign(SignedDistanceToLine(predicted[k], on_beyond)) * Sign(normal_along_scan);
      std::vector<int> signs;
      if (centre) {
        signs = {line.kind.marking == Marking::kDark ? -1 : 1};
      } else if (const int polarity = ExpectedPolarity(line); polarity != 0) {
        signs = {polarity * increasing_offset};
      } else {
        signs = {1, -1};  // an edge of unknown sides, a thin line: the sign with more points
      }
      const std::vector<Eigen::Vector3d> neighbours = neighbours_of(k, false);
      std::optional<FittedEdge> best;
      for (const int sign : signs) {
        std::optional<FittedEdge> edge =
            scan(k, predicted[k], sign, neighbours, kBandPx, kMinWindowPx);
        if (edge && (!best || edge->inliers.size() > best->inliers.size())) {
          best = std::move(edge);
          sign_of[k] = sign;
        }
      }
      // A line of the previous frame not found: the whole image is searched.
      if (!best) return std::nullopt;
      first[k] = best->line;
      found_at[static_cast<std::size_t>(indices[k])] = best->line;
    }
    // Second pass: each line in the markings detector's window around its first fit, bounded by
    // the other lines' first fits, a marking's other edge included; down to a window of 1 px
    // (edges 3 px apart, where the other edge's blur moves the step's peak by 0.03 px).
    std::vector<Eigen::Vector3d> fitted;
    for (std::size_t k = 0; k < indices.size(); ++k) {
      const std::vector<Eigen::Vector3d> neighbours = neighbours_of(k, true);
      std::optional<FittedEdge> edge =
          scan(k, first[k], sign_of[k], neighbours, kWindowPx, kMinWindowPx);
      // Not found, or not straight: the whole image is searched.
      if (!edge || NotStraight(*edge, set.set.name, options)) return std::nullopt;
      LineObservation observation;
      observation.set = set.set.name;
      observation.index = indices[k];
      observation.points = std::move(edge->inliers);
      detection.frame.lines.push_back(std::move(observation));
      fitted.push_back(edge->line);
      ++found;
    }
    detection.vanishing_rays[s] = VanishingRayOfLines(K, fitted);
  }
  if (found == 0) return std::nullopt;
  return detection;
}

}  // namespace groundcal::internal
