#include "test_util.h"

#include <algorithm>
#include <cmath>

#include "fixtures/worked_example.h"
#include "groundcal/projection.h"

namespace groundcal::testing {

std::string SourcePath(const std::string& relative) {
  return std::string(GROUNDCAL_SOURCE_DIR) + "/" + relative;
}

Eigen::Matrix3d WorkedExampleK() { return fixtures::WorkedExampleCamera().K(); }

GroundPose WorkedExamplePose() { return fixtures::WorkedExamplePose(); }

GroundPose RandomPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto in = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  GroundPose p;
  p.yaw = in(-10.0, 10.0);
  p.pitch = in(-30.0, 5.0);
  p.roll = in(-10.0, 10.0);
  p.height = in(0.2, 3.0);
  p.lateral = in(-1.0, 1.0);
  return p;
}

LineSetView SyntheticView(const Eigen::Matrix3d& K, int width, int height, const GroundPose& pose,
                          const std::string& name, double direction_deg,
                          const std::vector<double>& offsets, const std::vector<double>& distances,
                          double sigma, std::mt19937_64* rng, bool vanishing_point, int min_points,
                          double margin) {
  const GroundFromCamera g = GroundFromCamera::FromPose(pose);
  const double a = direction_deg * kDegToRad;
  const Eigen::Vector2d u(std::cos(a), std::sin(a)), w(-std::sin(a), std::cos(a));
  // Distances are measured along the line from the foot of the camera's perpendicular.
  const Eigen::Vector2d foot = g.translation.head<2>();
  std::normal_distribution<double> noise(0.0, 1.0);
  LineSetView view;
  view.name = name;
  view.direction_deg = direction_deg;
  for (double offset : offsets) {
    const double s0 = u.dot(foot);
    std::vector<Eigen::Vector2d> points;
    for (double d : distances) {
      const Eigen::Vector2d ground = offset * w + (s0 + d) * u;
      const auto pixel = ProjectGroundPoint(K, g, ground);
      if (!pixel) continue;
      if (pixel->x() < -margin || pixel->y() < -margin || pixel->x() > width - 1 + margin ||
          pixel->y() > height - 1 + margin) {
        continue;
      }
      Eigen::Vector2d p = *pixel;
      if (sigma > 0.0) p += sigma * Eigen::Vector2d(noise(*rng), noise(*rng));
      points.push_back(p);
    }
    if (static_cast<int>(points.size()) < min_points) continue;
    view.offsets.push_back(offset);
    view.points.push_back(points);
  }
  if (vanishing_point) {
    const Eigen::Vector3d v = VanishingPoint(K, g, Eigen::Vector3d(u.x(), u.y(), 0.0));
    view.vanishing_point = Eigen::Vector2d(v.x() / v.z(), v.y() / v.z());
  }
  return view;
}

PoseDiff MaxDifference(const GroundPose& a, const GroundPose& b) {
  PoseDiff d;
  d.angle_deg =
      std::max({std::abs(std::remainder(a.yaw - b.yaw, 360.0)), std::abs(a.pitch - b.pitch),
                std::abs(std::remainder(a.roll - b.roll, 360.0))});
  d.length_m = std::max(std::abs(a.height - b.height), std::abs(a.lateral - b.lateral));
  return d;
}

}  // namespace groundcal::testing
