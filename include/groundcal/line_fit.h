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

// FitLine (or, with `anchor`, FitLineThroughPoint) that leaves gross outliers out: the lines
// through two of the points (or through the anchor and one point) are tried, the one with the
// most points within `threshold` px wins (ties: the smaller sum of their distances), and the
// line is fitted again to those points, twice. Every such line is tried for up to 64 points
// (2048 with an anchor); otherwise lines are drawn from a stream seeded by the number of points
// until the best one's support makes a miss of the inliers' line less likely than 1e-12
// (RANSAC's adaptive count), 2048 at most: deterministic, and linear in the points (a pass over
// them per line tried). `kept`, when given, receives the number of points of the final fit.
Eigen::Vector3d FitLineRejectingOutliers(const std::vector<Eigen::Vector2d>& points,
                                         const Eigen::Vector2d* anchor, double threshold,
                                         int* kept = nullptr);

}  // namespace groundcal
