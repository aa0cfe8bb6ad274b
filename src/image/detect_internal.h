// Internal to the image layer: the two detectors behind Detector::Detect and the geometry they
// share.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/detect.h"

namespace groundcal::internal {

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

// Painted lines, tape, joints and edges: segments, vanishing points, association, sub-pixel
// edges (marking_detect.cc).
FrameDetection DetectMarkings(const cv::Mat& grey, const CameraIntrinsics& camera,
                              const Target& target, const std::vector<DetectionLineSet>& sets,
                              const DetectOptions& options, const std::optional<GroundPose>& prior,
                              const std::string& id);

}  // namespace groundcal::internal
