// Fitting image lines to observed points.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace groundcal {

// Total-least-squares line through the points (at least two distinct ones), as a homogeneous
// line scaled like NormalizeLine (projection.h). Throws DegenerateError otherwise.
Eigen::Vector3d FitLine(const std::vector<Eigen::Vector2d>& points);

// The line through `anchor` (a vanishing point) that best fits the points (at least one of
// them away from the anchor), in the total-least-squares sense. Throws DegenerateError.
Eigen::Vector3d FitLineThroughPoint(const std::vector<Eigen::Vector2d>& points,
                                    const Eigen::Vector2d& anchor);

// FitLine (or, with `anchor`, FitLineThroughPoint) that leaves gross outliers out: every line
// through two of the points (or through the anchor and one point) is tried, the one with the
// most points within `threshold` px wins (ties: the smaller sum of their distances), and the
// line is fitted again to those points, twice. Deterministic; O(n^3) for n points, meant for
// the tens of points of a detected line. `kept`, when given, receives the number of points of
// the final fit.
Eigen::Vector3d FitLineRejectingOutliers(const std::vector<Eigen::Vector2d>& points,
                                         const Eigen::Vector2d* anchor, double threshold,
                                         int* kept = nullptr);

}  // namespace groundcal
