#include "drive_variance.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace groundcal::problems {

double VarianceOfMean(const std::vector<double>& series) {
  const int n = static_cast<int>(series.size());
  if (n < 2) return 0.0;
  const double mean = std::accumulate(series.begin(), series.end(), 0.0) / n;
  std::vector<double> r(series.size());
  std::transform(series.begin(), series.end(), r.begin(), [&](double v) { return v - mean; });
  auto autocovariance = [&](int lag) {
    double sum = 0.0;
    for (int t = 0; t + lag < n; ++t) sum += r[t] * r[t + lag];
    return sum / n;
  };
  const double gamma0 = autocovariance(0);
  if (!(gamma0 > 0.0)) return 0.0;
  // Andrews' plug-in bandwidth for the Bartlett kernel from the lag-1 autocorrelation rho:
  // 1.1447 (alpha n)^(1/3), alpha = 4 rho^2 / ((1 - rho)^2 (1 + rho)^2).
  const double rho = std::clamp(autocovariance(1) / gamma0, -0.999, 0.999);
  const double alpha = 4.0 * rho * rho / ((1.0 - rho) * (1.0 - rho) * (1.0 + rho) * (1.0 + rho));
  const double bandwidth = std::min(1.1447 * std::cbrt(alpha * n), static_cast<double>(n - 1));
  double long_run = gamma0;
  for (int lag = 1; lag < bandwidth; ++lag) {
    long_run += 2.0 * (1.0 - lag / bandwidth) * autocovariance(lag);
  }
  // The Bartlett weights keep the sum >= 0 up to rounding.
  return std::max(long_run, 0.0) / n;
}

}  // namespace groundcal::problems
