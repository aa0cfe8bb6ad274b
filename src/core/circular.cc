// Angles on the circle (circular.h).
#include "groundcal/circular.h"

#include <cmath>
#include <vector>

#include "groundcal/pose.h"

namespace groundcal {

double WrappedDeg(double degrees) { return std::remainder(degrees, 360.0); }

double CircularMeanDeg(const std::vector<double>& degrees) {
  double s = 0.0, c = 0.0;
  for (const double d : degrees) {
    s += std::sin(d * kDegToRad);
    c += std::cos(d * kDegToRad);
  }
  if (std::hypot(s, c) <= 1e-12 * static_cast<double>(degrees.size())) return 0.0;
  return std::atan2(s, c) * kRadToDeg;
}

std::vector<double> UnwrappedAboutDeg(std::vector<double> degrees, double centre) {
  for (double& d : degrees) d = centre + WrappedDeg(d - centre);
  return degrees;
}

}  // namespace groundcal
