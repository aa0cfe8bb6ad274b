// Fitting image lines to observed points.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace groundcal {

// Total-least-squares line through the points (at least two distinct ones), as a homogeneous
// line scaled like NormalizeLine (projection.h). Throws DegenerateError otherwise.
Eigen::Vector3d FitLine(const std::vector<Eigen::Vector2d>& points);

// The line through `anchor` (a vanishing point) that best fits the points (at least one of
// them away from the anchor), in the total-least-squares sense. Throws DegenerateError.
Eigen::Vector3d FitLineThroughPoint(const std::vector<Eigen::Vector2d>& points,
                                    const Eigen::Vector2d& anchor);

}  // namespace groundcal
