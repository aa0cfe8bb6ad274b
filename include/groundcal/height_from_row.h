// Height from one image row: the paper's "dynamic height compensation" (eq. 11-15), exact
// (geometry.md, "Height from one image row").
#pragma once

#include <Eigen/Core>

namespace groundcal {

struct HeightFromRowResult {
  double height = 0.0;   // m
  double lateral = 0.0;  // m, the camera's coordinate along w (its Y for a set along X)
};

// With the rotation R_gc known, two ideal pixels `pixel_a`, `pixel_b` on two lines of a set
// with direction u and offsets `offset_a`, `offset_b` (usually on one image row, but any two
// pixels on the two lines will do) give the height, and the lateral position as a by-product.
// Throws DegenerateError when a pixel is at or above the horizon or the two pixels project to
// the same offset.
HeightFromRowResult HeightFromRow(const Eigen::Matrix3d& K,
                                  const Eigen::Matrix3d& ground_from_camera_rotation,
                                  const Eigen::Vector3d& direction, const Eigen::Vector2d& pixel_a,
                                  double offset_a, const Eigen::Vector2d& pixel_b, double offset_b);

// The pixel where the homogeneous image line crosses image row j. Throws DegenerateError when
// the line is (nearly) parallel to the rows.
Eigen::Vector2d RowCrossing(const Eigen::Vector3d& line, double row);

}  // namespace groundcal
