// Angles on the circle (degrees): yaw and roll wrap at +-180, so that a mean, a median or a
// spread taken number by number is wrong near the wrap (src/core/circular.cc).
#pragma once

#include <vector>

namespace groundcal {

// An angle (deg) wrapped to [-180, 180] (std::remainder's range).
double WrappedDeg(double degrees);

// The circular mean (the direction of the mean of the unit vectors; 0 when there is none or
// they cancel), and the values unwrapped about `centre` (each moved by whole turns to within 180
// deg of it), on which a median, a spread or an interpolation means what it says. Together they
// give the circular median of values that lie within a half circle (MedianPose,
// calibration_file.h): the median of the values unwrapped about their circular mean.
double CircularMeanDeg(const std::vector<double>& degrees);
std::vector<double> UnwrappedAboutDeg(std::vector<double> degrees, double centre);

}  // namespace groundcal
