// Internal to the image layer: the two detectors behind Detector::Detect and the geometry they
// share.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "groundcal/detect.h"

namespace groundcal::internal {

constexpr double kHorizonMarginPx = 12.0;   // edge points this far below the horizon, at least
constexpr double kMinInlierFraction = 0.7;  // fewer: the line is not straight (a curve)

// ---- measuring one image line (edge_scan.cc) --------------------------------------------------

// Sub-pixel points of one image line (undistorted homogeneous `line`) on the raw image: along
// rows when the line is steeper than 45 deg, else along columns; the gradient's extremum of
// the expected sign (`sign_along_scan`, +1: brighter towards increasing i or j) within the
// window, refined by a parabola; an extremum at the window's border is no point. The window:
// `half_width_px` either side of the line, less where `neighbours` (the set's other lines) come
// nearer than twice that (d / 2 - 0.5 px for a neighbour d px away); where it would be narrower
// than `min_half_width_px` the scan line is skipped. With `ridge_edges` (a marking's two edge
// lines) the centre of a narrow marking instead: where its edges are less than 4 px apart, the
// extremum of the grey level (`sign_along_scan` +1: a bright ridge, -1 a dark one); the
// midpoint's perspective bias there is far below 0.01 px. Raw pixels.
std::vector<Eigen::Vector2d> EdgePoints(const cv::Mat& grey, const CameraIntrinsics& camera,
                                        const Eigen::Vector3d& line, int sign_along_scan,
                                        const std::vector<Eigen::Vector3d>& neighbours,
                                        const std::vector<Eigen::Vector3d>* ridge_edges,
                                        const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                                        double min_gradient, double half_width_px = 3.0,
                                        double min_half_width_px = 1.5);

// The part of `line` inside the image and at least `margin_px` below the horizon (through
// `vanishing_pixel`; `down`: the horizon's unit normal towards the ground), in undistorted
// pixels: the segment to scan. Without a vanishing pixel (v at infinity) the whole part inside
// the image. The raw window checks of EdgePoints keep every sample inside the raw image.
std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> ScanExtent(
    const Eigen::Vector3d& line, const std::optional<Eigen::Vector2d>& vanishing_pixel,
    const CameraIntrinsics& camera, const Eigen::Vector2d& down, double margin_px);

// A line's edge points fitted: the consensus fit (FitLineRejectingOutliers, DetectOptions::
// outlier_px) in undistorted pixels, the points within outlier_px of it (raw pixels), and how
// straight they lie.
struct FittedEdge {
  Eigen::Vector3d line = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector2d> inliers;
  std::size_t points = 0;  // before the outliers were dropped
  double rms_px = 0.0;     // of the inliers, undistorted
  double inlier_fraction = 0.0;
};
// nullopt: fewer points, or fewer inliers, than DetectOptions::min_points_per_line (the line is
// not used).
std::optional<FittedEdge> FitEdge(const CameraIntrinsics& camera,
                                  const std::vector<Eigen::Vector2d>& raw,
                                  const DetectOptions& options);
// The reason a fitted line is refused as not straight ("line <name> is not straight: ..."), or
// nullopt: inliers' RMS within max_line_rms_px and at least kMinInlierFraction of the points.
// How far the parabola across `line` through `points` bows from its chord over their extent
// (the sagitta), in the points' units: a straight line's is noise, a curve's grows with length.
double BowPx(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& line);

std::optional<std::string> NotStraight(const FittedEdge& edge, const std::string& name,
                                       const DetectOptions& options);

// A detection line's expected polarity along increasing offset: +1 when the ground gets
// brighter across it, -1 darker, 0 either (an edge of unknown sides, a thin line).
inline int ExpectedPolarity(const DetectionLine& line) {
  if (line.side == EdgeSide::kLine) return 0;
  const int towards_inside = line.side == EdgeSide::kLower ? 1 : -1;
  return line.kind.marking == Marking::kDark ? -towards_inside : towards_inside;
}

// A detection line measured as the ridge of the grey level (EdgePoints with `ridge_edges`): a
// marking's centre (w > 0, where its edges are too close), or a thin line (w = 0: a joint, a
// tape too narrow to give its width), bright or dark; not an edge.
inline bool MeasuredAsRidge(const DetectionLine& line) {
  return line.side == EdgeSide::kLine && line.kind.marking != Marking::kEdge;
}
inline bool IsThinLine(const DetectionLine& line) {
  return MeasuredAsRidge(line) && !(line.kind.marking_width > 0.0);
}

// ---- the detectors ----------------------------------------------------------------------------

// The vanishing point of lines given in undistorted pixels (homogeneous, any scale) as a unit
// ray K^-1 v in the camera frame: the least-squares point of the lines scaled to unit normals
// (the smallest singular vector; lines parallel in the image give a ray with z = 0). nullopt for
// fewer than two lines.
std::optional<Eigen::Vector3d> VanishingRayOfLines(const Eigen::Matrix3d& K,
                                                   const std::vector<Eigen::Vector3d>& lines);

// Chessboard mode: the board's inner corners (findChessboardCornersSB, else the classic detector
// with cornerSubPix), ordered as FromBoardOnGround has them (board x up the image, board y to
// its right: the camera above the board), as the sets `rows` and `columns`. No vanishing rays:
// a board may be moved between frames, so the sequence's band does not apply.
FrameDetection DetectChessboard(const cv::Mat& grey, const TargetChessboard& board,
                                const std::string& id);

// A chessboard's symmetry: its origin may be taken at the opposite corner (yaw turned by 180 deg,
// X and lateral by the board's size), or for a square pattern at any corner. The frame (of
// DetectChessboard) relabelled at each corner its symmetry allows, keeping the handedness: the
// frame itself first, then the board turned by a half (and, when square, by a quarter either
// way). A frame whose lines are not the whole board: itself alone.
std::vector<Frame> ChessboardTurns(const Frame& frame, const TargetChessboard& board);

// Painted lines, tape, joints and edges: segments, vanishing points, association, sub-pixel
// edges (marking_detect.cc).
FrameDetection DetectMarkings(const cv::Mat& grey, const CameraIntrinsics& camera,
                              const Target& target, const std::vector<DetectionLineSet>& sets,
                              const DetectOptions& options, const std::optional<GroundPose>& prior,
                              const std::string& id);

// The band search (band_search.cc): each line of `previous` (a used frame) scanned only in a
// band around where `previous_pose` (its closed form) puts it, fitted, and scanned again around
// that fit as the markings detector scans. nullopt when a line of `previous` is not found with
// enough points or is not straight, or `previous` names a line the sets do not have: the whole
// image must be searched. The result has no segments and `band_search` set; its lines are not
// yet checked against one pose.
std::optional<FrameDetection> DetectInBands(const cv::Mat& grey, const CameraIntrinsics& camera,
                                            const Target& target,
                                            const std::vector<DetectionLineSet>& sets,
                                            const DetectOptions& options, const Frame& previous,
                                            const GroundPose& previous_pose, const std::string& id);

}  // namespace groundcal::internal
