#include "groundcal/line_fit.h"

#include <Eigen/Eigenvalues>

#include "groundcal/error.h"
#include "groundcal/projection.h"

namespace groundcal {
namespace {

// Direction of largest spread of points about a centre: the eigenvector of the scatter matrix
// with the larger eigenvalue. Returns false when the points do not spread at all.
bool PrincipalDirection(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& centre,
                        Eigen::Vector2d* direction) {
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  double scale = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector2d d = p - centre;
    scatter += d * d.transpose();
    scale = std::max(scale, d.cwiseAbs().maxCoeff());
  }
  // Points that coincide to ~1e-9 of their distance from the image origin are one point.
  const double tiny = 1e-9 * std::max(1.0, centre.cwiseAbs().maxCoeff());
  if (scale <= tiny) return false;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
  *direction = eig.eigenvectors().col(1);
  return true;
}

}  // namespace

Eigen::Vector3d FitLine(const std::vector<Eigen::Vector2d>& points) {
  if (points.size() < 2) {
    throw DegenerateError("a line needs at least two points, it has " +
                          std::to_string(points.size()));
  }
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& p : points) centre += p;
  centre /= static_cast<double>(points.size());
  Eigen::Vector2d direction;
  if (!PrincipalDirection(points, centre, &direction)) {
    throw DegenerateError("all points of a line coincide");
  }
  const Eigen::Vector2d normal(-direction.y(), direction.x());
  return NormalizeLine(Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(centre)));
}

Eigen::Vector3d FitLineThroughPoint(const std::vector<Eigen::Vector2d>& points,
                                    const Eigen::Vector2d& anchor) {
  if (points.empty()) throw DegenerateError("a line needs at least one point");
  Eigen::Vector2d direction;
  if (!PrincipalDirection(points, anchor, &direction)) {
    throw DegenerateError("the points of a line coincide with the vanishing point");
  }
  const Eigen::Vector2d normal(-direction.y(), direction.x());
  return NormalizeLine(Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(anchor)));
}

}  // namespace groundcal
