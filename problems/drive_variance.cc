#include "drive_variance.h"

#include <algorithm>
#include <cmath>

namespace groundcal::problems {

namespace {

// Andrews' plug-in bandwidth for the Bartlett kernel from the lag-1 autocorrelation rho of a
// series centred on its mean: 1.1447 (alpha n)^(1/3), alpha = 4 rho^2 / ((1 - rho)^2 (1 + rho)^2),
// at most n - 1; 0 for a constant series.
double Bandwidth(const std::vector<double>& r) {
  const int n = static_cast<int>(r.size());
  double gamma0 = 0.0, gamma1 = 0.0;
  for (int t = 0; t < n; ++t) gamma0 += r[t] * r[t];
  for (int t = 0; t + 1 < n; ++t) gamma1 += r[t] * r[t + 1];
  if (!(gamma0 > 0.0)) return 0.0;
  const double rho = std::clamp(gamma1 / gamma0, -0.999, 0.999);
  const double alpha = 4.0 * rho * rho / ((1.0 - rho) * (1.0 - rho) * (1.0 + rho) * (1.0 + rho));
  return std::min(1.1447 * std::cbrt(alpha * n), static_cast<double>(n - 1));
}

}  // namespace

Eigen::MatrixXd CovarianceOfMean(const std::vector<Eigen::VectorXd>& series, int max_lag) {
  if (series.empty()) return Eigen::MatrixXd();
  const int n = static_cast<int>(series.size());
  const int d = static_cast<int>(series.front().size());
  Eigen::MatrixXd r(d, n);
  for (int t = 0; t < n; ++t) r.col(t) = series[t];
  if (n < 2) return Eigen::MatrixXd::Zero(d, d);
  r.colwise() -= r.rowwise().mean();
  double bandwidth = 0.0;
  for (int k = 0; k < d; ++k) {
    std::vector<double> values(n);
    for (int t = 0; t < n; ++t) values[t] = r(k, t);
    bandwidth = std::max(bandwidth, Bandwidth(values));
  }
  bandwidth = std::min(bandwidth, static_cast<double>(max_lag));
  // Gamma_0 + sum over lags of the Bartlett weight times (Gamma_j + Gamma_j^T), each Gamma_j the
  // sample autocovariance sum_t r_(t+j) r_t^T / n: positive semi-definite up to rounding.
  Eigen::MatrixXd long_run = r * r.transpose() / n;
  for (int lag = 1; lag < bandwidth; ++lag) {
    const Eigen::MatrixXd gamma =
        r.rightCols(n - lag) * r.leftCols(n - lag).transpose() / static_cast<double>(n);
    long_run += (1.0 - lag / bandwidth) * (gamma + gamma.transpose());
  }
  return long_run / n;
}

Eigen::MatrixXd CovarianceOfSum(const std::vector<Eigen::VectorXd>& series, int k) {
  const int n = static_cast<int>(series.size());
  if (k < 1 || n <= k) return Eigen::MatrixXd();
  const int d = static_cast<int>(series.front().size());
  Eigen::MatrixXd r(d, n);
  for (int t = 0; t < n; ++t) r.col(t) = series[t];
  r.colwise() -= r.rowwise().mean();
  Eigen::MatrixXd sum = k * (r * r.transpose()) / n;
  for (int lag = 1; lag < k; ++lag) {
    const Eigen::MatrixXd gamma =
        r.rightCols(n - lag) * r.leftCols(n - lag).transpose() / static_cast<double>(n);
    sum += (k - lag) * (gamma + gamma.transpose());
  }
  return sum;
}

double VarianceOfMean(const std::vector<double>& series) {
  std::vector<Eigen::VectorXd> vectors(series.size(), Eigen::VectorXd(1));
  for (std::size_t t = 0; t < series.size(); ++t) vectors[t][0] = series[t];
  if (series.size() < 2) return 0.0;
  return std::max(CovarianceOfMean(vectors)(0, 0), 0.0);
}

}  // namespace groundcal::problems
