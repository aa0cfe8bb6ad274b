#include "groundcal/projection.h"

#include <cmath>

#include "groundcal/dataset.h"
#include "groundcal/error.h"

namespace groundcal {

Eigen::Vector3d GroundDirection(double direction_deg) {
  const double a = direction_deg * kDegToRad;
  return Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
}

Eigen::Vector3d LineSet::Direction() const { return GroundDirection(direction_deg); }

Eigen::Vector3d LineSet::Normal() const {
  const double a = direction_deg * kDegToRad;
  return Eigen::Vector3d(-std::sin(a), std::cos(a), 0.0);
}

std::optional<Eigen::Vector2d> ProjectGroundPoint(const Eigen::Matrix3d& K,
                                                  const GroundFromCamera& pose,
                                                  const Eigen::Vector2d& ground, double* depth) {
  const Eigen::Vector3d p_c =
      pose.rotation.transpose() * (Eigen::Vector3d(ground.x(), ground.y(), 0.0) - pose.translation);
  if (depth != nullptr) *depth = p_c.z();
  if (!(p_c.z() > 0.0)) return std::nullopt;
  const Eigen::Vector3d h = K * p_c;
  return Eigen::Vector2d(h.x() / h.z(), h.y() / h.z());
}

Eigen::Vector3d NormalizeLine(const Eigen::Vector3d& line) {
  if (!line.allFinite()) throw DegenerateError("NormalizeLine: the line is not finite");
  const double norm = line.head<2>().norm();
  if (!(norm > 0.0)) {
    throw DegenerateError(line.z() != 0.0
                              ? "NormalizeLine: the line at infinity (0, 0, c) has no direction "
                                "in the image to scale by"
                              : "NormalizeLine: the zero vector is not a line");
  }
  Eigen::Vector3d l = line / norm;
  // (l0, l1) so small that dividing by it overflows: as far as the image goes, at infinity.
  if (!l.allFinite()) {
    throw DegenerateError("NormalizeLine: the scaled line is not finite (a line at infinity)");
  }
  if (l.y() < 0.0 || (l.y() == 0.0 && l.x() < 0.0)) l = -l;
  return l;
}

Eigen::Vector3d ImageOfGroundLine(const Eigen::Matrix3d& K, const GroundFromCamera& pose,
                                  const Eigen::Vector3d& direction, double offset) {
  const double intrinsics[4] = {K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
  return NormalizeLine(
      GroundLineImage(pose.rotation, pose.translation, direction, offset, intrinsics));
}

Eigen::Vector3d VanishingPoint(const Eigen::Matrix3d& K, const GroundFromCamera& pose,
                               const Eigen::Vector3d& direction) {
  return K * (pose.rotation.transpose() * direction);
}

std::optional<Eigen::Vector3d> BackProjectToGround(const Eigen::Matrix3d& K,
                                                   const GroundFromCamera& pose,
                                                   const Eigen::Vector2d& pixel) {
  const Eigen::Vector3d ray = pose.rotation * K.inverse() * pixel.homogeneous();
  if (!(ray.z() < 0.0)) return std::nullopt;
  const double lambda = -pose.translation.z() / ray.z();
  Eigen::Vector3d ground = pose.translation + lambda * ray;
  ground.z() = 0.0;  // exactly on the plane
  return ground;
}

double SignedDistanceToLine(const Eigen::Vector3d& line, const Eigen::Vector2d& pixel) {
  return line.dot(pixel.homogeneous()) / line.head<2>().norm();
}

}  // namespace groundcal
