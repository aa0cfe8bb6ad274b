// Solves the worked example through the installed library and checks the answer.
#include <groundcal/closed_form.h>
#include <groundcal/projection.h>

#include <cmath>
#include <iostream>

int main() {
  using namespace groundcal;
  Eigen::Matrix3d K;
  K << 480, 0, 320, 0, 480, 240, 0, 0, 1;
  const GroundPose truth{1.0, -10.0, 0.5, 0.6, 0.3, {}};
  const GroundFromCamera g = GroundFromCamera::FromPose(truth);
  LineSetView view;
  view.name = "lanes";
  for (double offset : {-1.22, 0.0, 1.22}) {
    view.offsets.push_back(offset);
    std::vector<Eigen::Vector2d> points;
    for (double x : {4.0, 8.0, 16.0}) points.push_back(*ProjectGroundPoint(K, g, {x, offset}));
    view.points.push_back(points);
  }
  const GroundPose p = SolveLineSet(K, view, 0.0, std::nullopt).Pose();
  std::cout << "yaw " << p.yaw << " pitch " << p.pitch << " roll " << p.roll << " height "
            << p.height << " lateral " << p.lateral << '\n';
  const bool ok = std::abs(p.yaw - 1.0) < 1e-9 && std::abs(p.pitch + 10.0) < 1e-9 &&
                  std::abs(p.roll - 0.5) < 1e-9 && std::abs(p.height - 0.6) < 1e-12 &&
                  std::abs(p.lateral - 0.3) < 1e-12;
  return ok ? 0 : 1;
}
