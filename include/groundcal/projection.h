// Projection of ground points and ground lines, and back-projection of pixels to the ground
// (geometry.md, "Projection" and "A line set and its image"). Pixels here are ideal pinhole
// pixels: undistort raw pixels first (camera.h).
#pragma once

#include <Eigen/Core>
#include <optional>

#include "groundcal/pose.h"

namespace groundcal {

// The unit ground direction u = (cos a, sin a, 0) of a line set at `direction_deg` (a, from X
// towards Y).
Eigen::Vector3d GroundDirection(double direction_deg);

// Pixel of the ground point (X, Y, 0); nullopt when it is not in front of the camera. `depth`
// receives the camera-frame z.
std::optional<Eigen::Vector2d> ProjectGroundPoint(const Eigen::Matrix3d& K,
                                                  const GroundFromCamera& pose,
                                                  const Eigen::Vector2d& ground,
                                                  double* depth = nullptr);

// Homogeneous pixel line l (l . (i, j, 1) = 0) of the ground line {offset * w + s * u}, with u
// the unit direction and w = Z x u. Scaled so that l0^2 + l1^2 = 1, with l1 >= 0 (l0 > 0 when
// l1 = 0), as in worked-example.md. Throws DegenerateError (NormalizeLine) when the image is the
// line at infinity: the ground line lies in the camera's focal plane (the plane through the
// optical centre parallel to the image), where it is never seen.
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

// Scales a homogeneous line as ImageOfGroundLine does. Throws DegenerateError, with the reason,
// for the line at infinity (0, 0, c), the zero vector, a line with a non-finite coefficient, and
// one whose (l0, l1) are so small that the scaled line overflows.
Eigen::Vector3d NormalizeLine(const Eigen::Vector3d& line);

// ---- templated forms, shared by the Ceres residuals (problems/) -------------------------------
//
// `intrinsics` is (fx, fy, cx, cy); `rotation` is R_gc and `centre` the optical centre in G.

// Normal, in normalised camera coordinates, of the plane through the optical centre and the
// ground line {offset w + s u}: R_gc^T (u x (t - offset w)) (geometry.md).
template <typename T>
Eigen::Matrix<T, 3, 1> GroundLinePlaneNormal(const Eigen::Matrix<T, 3, 3>& rotation,
                                             const Eigen::Matrix<T, 3, 1>& centre,
                                             const Eigen::Vector3d& direction, const T& offset) {
  const Eigen::Matrix<T, 3, 1> u = direction.cast<T>();
  const Eigen::Matrix<T, 3, 1> w = Eigen::Vector3d::UnitZ().cross(direction).cast<T>();
  return rotation.transpose() * u.cross(centre - offset * w);
}

// Homogeneous pixel line K^-T n of a plane normal n, unnormalised.
template <typename T>
Eigen::Matrix<T, 3, 1> PixelLineOfNormal(const Eigen::Matrix<T, 3, 1>& n, const T* intrinsics) {
  const T& fx = intrinsics[0];
  const T& fy = intrinsics[1];
  const T& cx = intrinsics[2];
  const T& cy = intrinsics[3];
  return Eigen::Matrix<T, 3, 1>(n[0] / fx, n[1] / fy, n[2] - cx * n[0] / fx - cy * n[1] / fy);
}

// The image of a ground line: the homogeneous pixel line K^-T R_gc^T (u x (t - offset w)),
// unnormalised. The one formula for it: ImageOfGroundLine (double, normalised), the closed
// form's fit and the Ceres residuals all call this.
template <typename T>
Eigen::Matrix<T, 3, 1> GroundLineImage(const Eigen::Matrix<T, 3, 3>& rotation,
                                       const Eigen::Matrix<T, 3, 1>& centre,
                                       const Eigen::Vector3d& direction, const T& offset,
                                       const T* intrinsics) {
  return PixelLineOfNormal(GroundLinePlaneNormal(rotation, centre, direction, offset), intrinsics);
}

// Signed pixel distance from an ideal pixel to a homogeneous pixel line. A line whose (l0, l1)
// vanish (the image of a plane parallel to the image plane) gives a large, finite distance so
// that a solver passing through such a pose can go on.
template <typename T>
T SignedPixelDistance(const Eigen::Matrix<T, 3, 1>& line, const Eigen::Vector2d& pixel) {
  using std::sqrt;
  const T norm_sq = line[0] * line[0] + line[1] * line[1];
  const T num = line[0] * pixel.x() + line[1] * pixel.y() + line[2];
  return num / sqrt(norm_sq + T(1e-24));
}

// The pixel of a ground direction's vanishing point. A vanishing point at (or behind) infinity
// is pushed to a large finite distance (depth floor 1e-9) rather than divided by zero.
template <typename T>
Eigen::Matrix<T, 2, 1> VanishingPixel(const Eigen::Matrix<T, 3, 3>& rotation,
                                      const Eigen::Vector3d& direction, const T* intrinsics) {
  const Eigen::Matrix<T, 3, 1> d = rotation.transpose() * direction.cast<T>();
  T z = d[2];
  if (z < T(1e-9) && z > T(-1e-9)) z = z < T(0) ? T(-1e-9) : T(1e-9);
  return Eigen::Matrix<T, 2, 1>(intrinsics[0] * d[0] / z + intrinsics[2],
                                intrinsics[1] * d[1] / z + intrinsics[3]);
}

// The pixel of the ground point (x, y, 0). A point in the camera's focal plane is pushed to a
// depth of 1e-9 rather than divided by zero, so that a solver passing there can go on.
template <typename T>
Eigen::Matrix<T, 2, 1> GroundPointPixel(const Eigen::Matrix<T, 3, 3>& rotation,
                                        const Eigen::Matrix<T, 3, 1>& centre,
                                        const Eigen::Vector2d& ground, const T* intrinsics) {
  const Eigen::Matrix<T, 3, 1> p =
      rotation.transpose() * (Eigen::Vector3d(ground.x(), ground.y(), 0.0).cast<T>() - centre);
  T z = p[2];
  if (z < T(1e-9) && z > T(-1e-9)) z = z < T(0) ? T(-1e-9) : T(1e-9);
  return Eigen::Matrix<T, 2, 1>(intrinsics[0] * p[0] / z + intrinsics[2],
                                intrinsics[1] * p[1] / z + intrinsics[3]);
}

}  // namespace groundcal
