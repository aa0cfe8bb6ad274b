#include "groundcal/height_from_row.h"

#include <Eigen/Geometry>
#include <cmath>

#include "groundcal/error.h"

namespace groundcal {
namespace {

// Ground offset, along w, of the point seen at `pixel`, relative to the camera's foot, per metre
// of camera height: g(p) = -(R K^-1 p)_xy / (R K^-1 p)_z, dotted with w.
double OffsetPerMetre(const Eigen::Matrix3d& k_inv, const Eigen::Matrix3d& r_gc,
                      const Eigen::Vector3d& w, const Eigen::Vector2d& pixel) {
  const Eigen::Vector3d ray = r_gc * k_inv * pixel.homogeneous();
  if (!(ray.z() < -1e-12 * ray.norm())) {
    throw DegenerateError("a pixel used for the height is at or above the horizon");
  }
  return -(ray.x() * w.x() + ray.y() * w.y()) / ray.z();
}

}  // namespace

HeightFromRowResult HeightFromRow(const Eigen::Matrix3d& K,
                                  const Eigen::Matrix3d& ground_from_camera_rotation,
                                  const Eigen::Vector3d& direction, const Eigen::Vector2d& pixel_a,
                                  double offset_a, const Eigen::Vector2d& pixel_b,
                                  double offset_b) {
  const Eigen::Vector3d w = Eigen::Vector3d::UnitZ().cross(direction.normalized());
  const Eigen::Matrix3d k_inv = K.inverse();
  const double g_a = OffsetPerMetre(k_inv, ground_from_camera_rotation, w, pixel_a);
  const double g_b = OffsetPerMetre(k_inv, ground_from_camera_rotation, w, pixel_b);
  // a_k - b = h g(p_k) for both lines (geometry.md): the paper's eq. (15), exact.
  const double dg = g_a - g_b;
  if (!(std::abs(dg) > 1e-12 * (std::abs(g_a) + std::abs(g_b) + 1e-300))) {
    throw DegenerateError("the two pixels lie on the same ground line: no height follows");
  }
  if (offset_a == offset_b) throw DegenerateError("the two lines have equal offsets");
  HeightFromRowResult r;
  r.height = (offset_a - offset_b) / dg;
  r.lateral = 0.5 * ((offset_a - r.height * g_a) + (offset_b - r.height * g_b));
  if (!(r.height > 0.0)) {
    throw DegenerateError("the pixels and offsets give a height below the ground");
  }
  return r;
}

Eigen::Vector2d RowCrossing(const Eigen::Vector3d& line, double row) {
  // l0 i + l1 j + l2 = 0 at j = row.
  if (!(std::abs(line.x()) > 1e-12 * line.head<2>().norm())) {
    throw DegenerateError("the image line is parallel to the image rows");
  }
  return Eigen::Vector2d(-(line.y() * row + line.z()) / line.x(), row);
}

}  // namespace groundcal
