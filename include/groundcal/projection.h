// Projection of ground points and ground lines, and back-projection of pixels to the ground
// (geometry.md, "Projection" and "A line set and its image"). Pixels here are ideal pinhole
// pixels: undistort raw pixels first (camera.h).
#pragma once

#include <optional>

#include <Eigen/Core>

#include "groundcal/pose.h"

namespace groundcal {

// Pixel of the ground point (X, Y, 0); nullopt when it is not in front of the camera. `depth`
// receives the camera-frame z.
std::optional<Eigen::Vector2d> ProjectGroundPoint(const Eigen::Matrix3d& K,
                                                  const GroundFromCamera& pose,
                                                  const Eigen::Vector2d& ground,
                                                  double* depth = nullptr);

// Homogeneous pixel line l (l . (i, j, 1) = 0) of the ground line {offset * w + s * u}, with u
// the unit direction and w = Z x u. Scaled so that l0^2 + l1^2 = 1, with l1 >= 0 (l0 > 0 when
// l1 = 0), as in worked-example.md.
Eigen::Vector3d ImageOfGroundLine(const Eigen::Matrix3d& K, const GroundFromCamera& pose,
                                  const Eigen::Vector3d& direction, double offset);

// Homogeneous vanishing point K R_gc^T u of a ground direction (z = 0 when it is at infinity).
Eigen::Vector3d VanishingPoint(const Eigen::Matrix3d& K, const GroundFromCamera& pose,
                               const Eigen::Vector3d& direction);

// Where the ray of a pixel meets the ground (Z = 0); nullopt when the ray does not go down.
std::optional<Eigen::Vector3d> BackProjectToGround(const Eigen::Matrix3d& K,
                                                   const GroundFromCamera& pose,
                                                   const Eigen::Vector2d& pixel);

// Signed distance in pixels from a pixel to a homogeneous line.
double SignedDistanceToLine(const Eigen::Vector3d& line, const Eigen::Vector2d& pixel);

// Scales a homogeneous line as ImageOfGroundLine does.
Eigen::Vector3d NormalizeLine(const Eigen::Vector3d& line);

}  // namespace groundcal
