// Test helpers for the residuals of problems/: evaluation through the ceres::CostFunction that
// a functor's Create() returns (so that the block sizes written there are exercised too), and a
// ceres::GradientChecker probe with an explained tolerance (COLMAP's reprojection_error_test).
// Shared by the *_residuals_test.cc and pose_models_test.cc.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <ceres/numeric_diff_options.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace groundcal::problems {

// ceres::GradientChecker compares the autodiff Jacobians (exact up to rounding, ~1e-16
// relative) with numeric ones from Ridders' extrapolation of central differences (Ceres' default
// NumericDiffOptions: initial step 1e-2 relative to the parameter, shrunk by 2 up to 10 times,
// stopping when the error estimate falls below 1e-12). A plain central difference with step h
// has error ~ h^2 f''' / 6 + eps |f| / h; Ridders cancels the h^2, h^4, ... terms, so for these
// smooth functions (compositions of sin, cos, products and one division, all derivatives O(1)
// relative at O(1) parameter scales) it settles at ~1e-10 relative or better, limited by the
// rounding term (measured at the probe points of residual_blocks.h: 1e-13 to 2e-11). 1e-7 is three
// orders above that, and a real mistake in a derivative (a dropped term, a wrong sign, a block read
// in the wrong order) gives an O(1) relative error, seven orders above. The probes record the worst
// relative error they saw as a test property (--gtest_output=xml).
inline constexpr double kGradientTol = 1e-7;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using CostPtr = std::unique_ptr<ceres::CostFunction>;
using Blocks = std::vector<const double*>;

inline void ExpectShape(const ceres::CostFunction& cost, int num_residuals,
                        const std::vector<int32_t>& block_sizes) {
  EXPECT_EQ(cost.num_residuals(), num_residuals);
  EXPECT_EQ(cost.parameter_block_sizes(), block_sizes);
}

// Residuals only; NaN (and a failure) when Evaluate returns false.
inline std::vector<double> Evaluate(const ceres::CostFunction& cost, const Blocks& blocks) {
  EXPECT_EQ(cost.parameter_block_sizes().size(), blocks.size());
  std::vector<double> residuals(cost.num_residuals(), kNaN);
  EXPECT_TRUE(cost.Evaluate(blocks.data(), residuals.data(), nullptr));
  return residuals;
}

inline double Evaluate1(const ceres::CostFunction& cost, const Blocks& blocks) {
  EXPECT_EQ(cost.num_residuals(), 1);
  return Evaluate(cost, blocks)[0];
}

// Residuals and all Jacobians (row-major, one per block), and what Evaluate returned.
struct Evaluation {
  bool returned = false;
  std::vector<double> residuals;
  std::vector<std::vector<double>> jacobians;

  bool AllFinite() const {
    for (double r : residuals) {
      if (!std::isfinite(r)) return false;
    }
    for (const auto& j : jacobians) {
      for (double v : j) {
        if (!std::isfinite(v)) return false;
      }
    }
    return true;
  }
  double MaxAbsResidual() const {
    double m = 0;
    for (double r : residuals) m = std::max(m, std::abs(r));
    return m;
  }
  double MaxAbsJacobian() const {
    double m = 0;
    for (const auto& j : jacobians) {
      for (double v : j) m = std::max(m, std::abs(v));
    }
    return m;
  }
  // Records the sizes as test properties (in --gtest_output=xml), for the record.
  void Record(const std::string& name) const {
    ::testing::Test::RecordProperty(name + "_max_abs_residual",
                                    (std::ostringstream() << MaxAbsResidual()).str());
    ::testing::Test::RecordProperty(name + "_max_abs_jacobian",
                                    (std::ostringstream() << MaxAbsJacobian()).str());
  }
};

inline Evaluation EvaluateWithJacobians(const ceres::CostFunction& cost, const Blocks& blocks) {
  Evaluation e;
  e.residuals.assign(cost.num_residuals(), kNaN);
  std::vector<double*> jacobians;
  for (int32_t size : cost.parameter_block_sizes()) {
    e.jacobians.emplace_back(static_cast<size_t>(cost.num_residuals() * size), kNaN);
  }
  for (auto& j : e.jacobians) jacobians.push_back(j.data());
  e.returned = cost.Evaluate(blocks.data(), e.residuals.data(), jacobians.data());
  return e;
}

// Probes `cost` at `blocks` with ceres::GradientChecker (tolerance: see kGradientTol), comparing
// the Jacobians in the tangent space of the manifolds.
//
// The checker's own verdict compares entry by entry, relative to the larger of the two values,
// and falls back to an absolute error only when one of them is exactly 0. An entry that is zero
// analytically but not exactly zero in floating point (on the quaternion manifold, the tangent
// direction "turn about G's Z" leaves pitch and roll unchanged, so those entries come out as
// ~1e-14 from autodiff and ~1e-13 from Ridders) then shows a relative error of ~1 that means
// nothing. So an entry counts as numerically zero, and is not compared, when both values are
// below kZeroFloor times the largest entry of its residual row; every other entry must agree to
// kGradientTol relative. kZeroFloor = 1e-10 is two orders above the rounding noise of Ridders'
// estimate (~1e-12 of the row's scale) and far below any genuine entry at the probe points.
//
// Blocks listed in `independent` must have an all-zero Jacobian; every other block must have a
// non-zero one, so that the probe is not passed vacuously.
inline constexpr double kZeroFloor = 1e-10;

inline ::testing::AssertionResult GradientsMatch(
    const ceres::CostFunction& cost, const Blocks& blocks,
    const std::vector<const ceres::Manifold*>& manifolds,
    const std::vector<int>& independent = {}) {
#if defined(__SANITIZE_ADDRESS__)
  // Under AddressSanitizer Eigen stops trusting malloc's alignment (Eigen/src/Core/util/
  // Memory.h), so this instrumented file frees the Jacobians of ProbeResults with Eigen's
  // hand-made aligned free while the uninstrumented libceres allocated them with plain malloc:
  // a false heap-buffer-overflow across the library boundary. The probes run in the ordinary
  // build (scripts/test); the sanitizer run checks everything else in the tests.
  (void)cost;
  (void)blocks;
  (void)manifolds;
  (void)independent;
  return ::testing::AssertionSuccess();
#endif
  const ceres::NumericDiffOptions options;
  const ceres::GradientChecker checker(&cost, &manifolds, options);
  ceres::GradientChecker::ProbeResults results;
  const bool probe_passed = checker.Probe(blocks.data(), kGradientTol, &results);
  if (!results.return_value) {
    return ::testing::AssertionFailure() << "evaluation failed: " << results.error_log;
  }
  const size_t num_blocks = blocks.size();
  if (results.local_jacobians.size() != num_blocks ||
      results.local_numeric_jacobians.size() != num_blocks) {
    return ::testing::AssertionFailure() << results.error_log;
  }
  // The residuals with and without Jacobians must agree (the checker tests this first); the Jet
  // and double evaluations may round differently, hence 1e-12 relative rather than equality.
  const std::vector<double> plain = Evaluate(cost, blocks);
  for (int i = 0; i < cost.num_residuals(); ++i) {
    if (std::abs(plain[i] - results.residuals[i]) > 1e-12 * std::max(1.0, std::abs(plain[i]))) {
      return ::testing::AssertionFailure() << "residual " << i << " differs with Jacobians";
    }
  }
  std::vector<double> row_scale(cost.num_residuals(), 0.0);
  for (const ceres::Matrix& j : results.local_jacobians) {
    for (int i = 0; i < j.rows(); ++i) {
      row_scale[i] = std::max(row_scale[i], j.row(i).cwiseAbs().maxCoeff());
    }
  }
  double worst = 0.0;
  for (size_t k = 0; k < num_blocks; ++k) {
    const ceres::Matrix& user = results.local_jacobians[k];
    const ceres::Matrix& numeric = results.local_numeric_jacobians[k];
    for (int i = 0; i < user.rows(); ++i) {
      for (int c = 0; c < user.cols(); ++c) {
        const double a = user(i, c), n = numeric(i, c);
        if (!std::isfinite(a) || !std::isfinite(n)) {
          return ::testing::AssertionFailure() << "non-finite Jacobian entry\n"
                                               << results.error_log;
        }
        const double size = std::max(std::abs(a), std::abs(n));
        if (size <= kZeroFloor * row_scale[i]) continue;  // numerically zero, both
        worst = std::max(worst, std::abs(a - n) / size);
      }
    }
    const bool zero = user.cwiseAbs().maxCoeff() == 0.0;
    const bool should_be_zero =
        std::find(independent.begin(), independent.end(), static_cast<int>(k)) != independent.end();
    if (zero != should_be_zero) {
      return ::testing::AssertionFailure()
             << "block " << k << " has " << (zero ? "a zero" : "a non-zero") << " Jacobian:\n"
             << user;
    }
  }
  ::testing::Test::RecordProperty("max_relative_error", (std::ostringstream() << worst).str());
  ::testing::Test::RecordProperty("checker_verdict", probe_passed ? "pass" : "numerical zeros");
  if (worst > kGradientTol) {
    return ::testing::AssertionFailure()
           << "worst relative error " << worst << " > " << kGradientTol << "\n"
           << results.error_log;
  }
  return ::testing::AssertionSuccess() << "max relative error " << worst;
}

}  // namespace groundcal::problems
