// Frame selection over a sequence: the vanishing point of each set against the sequence's
// median.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "groundcal/detect.h"

namespace groundcal {
namespace {

double Median(std::vector<double> values) {
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  double median = values[mid];
  if (values.size() % 2 == 0) {
    median = 0.5 * (median + *std::max_element(values.begin(), values.begin() + mid));
  }
  return median;
}

constexpr double kDegPerRad = 180.0 / M_PI;

}  // namespace

void SelectFrames(std::vector<FrameDetection>& frames, const DetectOptions& options) {
  std::size_t sets = 0;
  for (const FrameDetection& f : frames) sets = std::max(sets, f.vanishing_rays.size());
  for (std::size_t s = 0; s < sets; ++s) {
    // The rays of the frames still in, as (azimuth, elevation) in the camera frame, deg.
    std::vector<std::size_t> which;
    std::vector<double> azimuth, elevation;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const FrameDetection& f = frames[k];
      if (f.frame.rejected || s >= f.vanishing_rays.size() || !f.vanishing_rays[s]) continue;
      const Eigen::Vector3d& r = *f.vanishing_rays[s];
      which.push_back(k);
      azimuth.push_back(std::atan2(r.x(), r.z()) * kDegPerRad);
      elevation.push_back(std::atan2(r.y(), std::hypot(r.x(), r.z())) * kDegPerRad);
    }
    if (which.size() < 3) continue;
    const double az = Median(azimuth), el = Median(elevation);
    std::vector<double> deviation_az, deviation_el;
    for (std::size_t k = 0; k < which.size(); ++k) {
      deviation_az.push_back(std::abs(azimuth[k] - az));
      deviation_el.push_back(std::abs(elevation[k] - el));
    }
    const double band_az =
        options.vanishing_band_sigmas * std::max(0.1, 1.4826 * Median(deviation_az));
    const double band_el =
        options.vanishing_band_sigmas * std::max(0.1, 1.4826 * Median(deviation_el));
    for (std::size_t k = 0; k < which.size(); ++k) {
      if (deviation_az[k] <= band_az && deviation_el[k] <= band_el) continue;
      char text[200];
      std::snprintf(text, sizeof text,
                    "vanishing point of set %zu at azimuth %.2f deg, elevation %.2f deg: outside "
                    "the sequence's band (median %.2f, %.2f deg; +- %.2f, %.2f deg)",
                    s, azimuth[k], elevation[k], az, el, band_az, band_el);
      frames[which[k]].frame.rejected = text;
    }
  }
}

}  // namespace groundcal
