// The Ceres residuals of problems/: for every functor a nominal value worked out by hand (or read
// from worked-example.md), its whitening, a ceres::GradientChecker probe, and the degenerate
// geometry it has to survive. Everything is evaluated through the ceres::CostFunction that
// Create() returns, so that the block sizes written there are exercised too.
//
// Tolerances used throughout:
// - kPrintedTol = 1e-7 px for values computed from the numbers printed in worked-example.md. They
//   carry 10 decimals, so each coefficient and pixel is off by <= 5e-11; a line expression
//   a*i + b*j + c with |i|, |j| < 400 then carries <= 5e-11 * (400 + 400 + 1) ~ 4e-8 px.
// - kHandTol = 1e-9 for values worked out in closed form here in double precision: the
//   functors and the hand formulae differ only by rounding, ~1e-13 relative on values of
//   O(100) px.
// - kGradientTol, see GradientsMatch().
#include <ceres/cost_function.h>
#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <ceres/numeric_diff_options.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/pose.h"
#include "groundcal/projection.h"
#include "line_residuals.h"
#include "point_residuals.h"
#include "pose_models.h"
#include "prior_residuals.h"
#include "test_util.h"

namespace groundcal::problems {
namespace {

using groundcal::testing::MatrixNear;
using groundcal::testing::WorkedExampleK;
using groundcal::testing::WorkedExamplePose;

constexpr double kPrintedTol = 1e-7;
constexpr double kHandTol = 1e-9;

// ceres::GradientChecker compares the autodiff Jacobians (exact up to rounding, ~1e-16
// relative) with numeric ones from Ridders' extrapolation of central differences (Ceres' default
// NumericDiffOptions: initial step 1e-2 relative to the parameter, shrunk by 2 up to 10 times,
// stopping when the error estimate falls below 1e-12). A plain central difference with step h
// has error ~ h^2 f''' / 6 + eps |f| / h; Ridders cancels the h^2, h^4, ... terms, so for these
// smooth functions (compositions of sin, cos, products and one division, all derivatives O(1)
// relative at O(1) parameter scales) it settles at ~1e-10 relative or better, limited by the
// rounding term (measured at the probe points below: 1e-13 to 2e-11). 1e-7 is three orders above
// that, and a real mistake in a derivative (a dropped term, a wrong sign, a block read in the
// wrong order) gives an O(1) relative error, seven orders above. The probes record the worst
// relative error they saw as a test property (--gtest_output=xml).
constexpr double kGradientTol = 1e-7;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- worked-example.md, as printed ---------------------------------------------------------

const double kWorkedIntrinsics[4] = {480.0, 480.0, 320.0, 240.0};  // fx, fy, cx, cy
const Eigen::Vector2d kWorkedVanishingPixel(327.7687706698, 155.2920293869);

struct PrintedPoint {
  Eigen::Vector2d ground;  // (X, Y) on the ground
  Eigen::Vector2d pixel;
};
const PrintedPoint kPrintedPoints[] = {
    {Eigen::Vector2d(5.0, 1.22), Eigen::Vector2d(240.5271466575, 214.042109038)},
    {Eigen::Vector2d(10.0, 0.0), Eigen::Vector2d(342.4166491753, 184.569533879)},
    {Eigen::Vector2d(20.0, -1.22), Eigen::Vector2d(364.7593566038, 169.7611224005)},
    {Eigen::Vector2d(3.0, 0.5), Eigen::Vector2d(296.9530737262, 251.0842207603)},
};

// Image line a*i + b*j + c = 0 of the ground line Y = offset, a^2 + b^2 = 1, b > 0: its value at
// a pixel is the pixel's signed distance to it.
struct PrintedLine {
  double offset;
  Eigen::Vector3d abc;
  double At(const Eigen::Vector2d& p) const { return abc.dot(Eigen::Vector3d(p.x(), p.y(), 1)); }
};
const PrintedLine kPrintedLines[] = {
    {-1.22, Eigen::Vector3d(-0.3642796098, 0.9312896252, -25.2223759650)},
    {0.00, Eigen::Vector3d(-0.8943156543, 0.4474365994, 223.6454050493)},
    {1.22, Eigen::Vector3d(0.5585710533, 0.8294566766, -311.8901580809)},
};

// ---- the sign of the line-point residual -----------------------------------------------------
//
// The functor's line is l = K^-T n with n = R_gc^T m, m = u x c, c = t - a w, unnormalised. For
// the pixel p of a ground point P in front of the camera, K^-1 p~ = p_c / depth with
// p_c = R_gc^T (P - t), so, since m is normal to c = t - a w,
//   l . p~ = n . p_c / depth = m . (P - t) / depth = m . (P - a w) / depth,
// and with P - a w = s u + (w.P - a) w, m . u = 0 and m . w = det(u, c, w) = c . (w x u) = -c_z
// = -h:
//   residual = -h (w.P - a) / (depth |(l0, l1)| sigma).
// So for a camera above the ground the residual is negative for points on the +w side of the line
// (the left side for alpha = 0) and positive on the other: sign(a - w.P). The normalisation of
// ImageOfGroundLine (j coefficient >= 0) follows the image instead, so the two agree in magnitude
// and differ in sign line by line (for the worked example they agree for Y = 1.22 and disagree
// for Y = 0 and Y = -1.22).
double ExpectedLinePointSign(double offset, const Eigen::Vector3d& direction,
                             const Eigen::Vector2d& ground) {
  const Eigen::Vector3d w = Eigen::Vector3d::UnitZ().cross(direction);
  return offset - w.head<2>().dot(ground) > 0 ? 1.0 : -1.0;
}

// ---- parameter blocks ------------------------------------------------------------------------

// PerFramePose's blocks: the quaternion (w, x, y, z) of R_gc and the optical centre in G.
struct PerFrameBlocks {
  std::array<double, 4> quaternion;
  std::array<double, 3> centre;
};

PerFrameBlocks PerFrame(const GroundPose& pose, double x = 0.0) {
  const GroundFromCamera g = GroundFromCamera::FromPose(pose, x);
  const Eigen::Quaterniond q(g.rotation);
  return {{q.w(), q.x(), q.y(), q.z()}, {g.translation.x(), g.translation.y(), g.translation.z()}};
}

// MountPose's mount block (yaw, pitch, roll in radians, lateral, height) of a pose.
std::array<double, 5> Mount(const GroundPose& pose) {
  return {pose.yaw * kDegToRad, pose.pitch * kDegToRad, pose.roll * kDegToRad, pose.lateral,
          pose.height};
}

// A body block (pitch, roll, heave, heading, lateral).
std::array<double, 5> Body(double pitch, double roll, double heave, double heading,
                           double lateral) {
  return {pitch, roll, heave, heading, lateral};
}

constexpr std::array<double, 5> kZeroBody = {0, 0, 0, 0, 0};

Eigen::Vector3d Direction(double alpha_deg) {
  return Eigen::Vector3d(std::cos(alpha_deg * kDegToRad), std::sin(alpha_deg * kDegToRad), 0);
}

// ---- evaluation ------------------------------------------------------------------------------

using CostPtr = std::unique_ptr<ceres::CostFunction>;
using Blocks = std::vector<const double*>;

void ExpectShape(const ceres::CostFunction& cost, int num_residuals,
                 const std::vector<int32_t>& block_sizes) {
  EXPECT_EQ(cost.num_residuals(), num_residuals);
  EXPECT_EQ(cost.parameter_block_sizes(), block_sizes);
}

// Residuals only; NaN (and a failure) when Evaluate returns false.
std::vector<double> Evaluate(const ceres::CostFunction& cost, const Blocks& blocks) {
  EXPECT_EQ(cost.parameter_block_sizes().size(), blocks.size());
  std::vector<double> residuals(cost.num_residuals(), kNaN);
  EXPECT_TRUE(cost.Evaluate(blocks.data(), residuals.data(), nullptr));
  return residuals;
}

double Evaluate1(const ceres::CostFunction& cost, const Blocks& blocks) {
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

Evaluation EvaluateWithJacobians(const ceres::CostFunction& cost, const Blocks& blocks) {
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
constexpr double kZeroFloor = 1e-10;

::testing::AssertionResult GradientsMatch(const ceres::CostFunction& cost, const Blocks& blocks,
                                          const std::vector<const ceres::Manifold*>& manifolds,
                                          const std::vector<int>& independent = {}) {
#if defined(__SANITIZE_ADDRESS__)
  // Under AddressSanitizer Eigen stops trusting malloc's alignment (Eigen/src/Core/util/
  // Memory.h), so this instrumented file frees the Jacobians of ProbeResults with Eigen's
  // hand-made aligned free while the uninstrumented libceres allocated them with plain malloc:
  // a false heap-buffer-overflow across the library boundary. The probes run in the ordinary
  // build (scripts/test); the sanitizer run checks everything else in this file.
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

// ---- a general point for the probes ----------------------------------------------------------
//
// Every angle and offset non-zero, non-square intrinsics, a line set at 20 deg so that the X of
// the centre matters, and a pixel off the line, so that no Jacobian entry is zero by symmetry.

GroundPose ProbePose() {
  GroundPose p;
  p.yaw = 3.0;
  p.pitch = -12.0;
  p.roll = 2.0;
  p.height = 1.1;
  p.lateral = -0.4;
  return p;
}
constexpr double kProbeX = 0.7;
const double kProbeIntrinsics[4] = {500.0, 470.0, 330.0, 250.0};
const Eigen::Vector3d kProbeDirection = Direction(20.0);
constexpr double kProbeOffset = 0.9;
const Eigen::Vector2d kProbePixel(410.0, 300.0);
const Eigen::Vector2d kProbeVanishingPoint(360.0, 120.0);
constexpr double kProbeSigma = 0.7;
const std::array<double, 5> kProbeMount = {0.03, -0.2, 0.02, 0.25, 1.3};
const std::array<double, 5> kProbeBody = {0.01, -0.015, 0.02, 0.05, -0.1};
constexpr double kProbeCameraX = 1.2;

// ---- a hand formula for a level mount --------------------------------------------------------
//
// Mount yaw = pitch = roll = 0, body roll = heading = 0, body pitch p, lines along X at offset a.
// Then R_gc = Ry(-p) N and t = (0, bl, heave) + Ry(-p) (x, ml, mh), so b = bl + ml and the height
// is h = heave + x sin p + mh cos p. With m = u x (t - a w) = (0, -h, b - a),
//   Ry(-p)^T m = (sin p (b - a), -h, cos p (b - a)),   N^T v = (-v_y, -v_z, v_x),
//   n = (h, -cos p (b - a), sin p (b - a)),
// and the distance of pixel (i, j) to l = K^-T n is
//   (n0 (i - cx) / fx + n1 (j - cy) / fy + n2) / sqrt((n0 / fx)^2 + (n1 / fy)^2).
double LevelMountDistance(double body_pitch, double heave, double body_lateral, double camera_x,
                          double mount_lateral, double mount_height, double offset,
                          const double* intrinsics, const Eigen::Vector2d& pixel) {
  const double fx = intrinsics[0], fy = intrinsics[1], cx = intrinsics[2], cy = intrinsics[3];
  const double b = body_lateral + mount_lateral;
  const double h = heave + camera_x * std::sin(body_pitch) + mount_height * std::cos(body_pitch);
  const Eigen::Vector3d n(h, -std::cos(body_pitch) * (b - offset),
                          std::sin(body_pitch) * (b - offset));
  return (n[0] * (pixel.x() - cx) / fx + n[1] * (pixel.y() - cy) / fy + n[2]) /
         std::hypot(n[0] / fx, n[1] / fy);
}

// =============================================================================================
// Pose models
// =============================================================================================

TEST(PoseModels, PerFrameQuaternionGivesTheWorkedExampleRotation) {
  Eigen::Matrix3d printed;
  printed << 0.0159366257, -0.1737674183, 0.984657762, -0.9998360705, 0.0056947432, 0.0171872652,
      -0.0085939598, -0.9847702546, -0.1736481777;
  const PerFrameBlocks b = PerFrame(WorkedExamplePose());
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  PerFramePose()(b.quaternion.data(), b.centre.data(), &r, &t);
  EXPECT_TRUE(MatrixNear(r, printed, 1e-9));  // printed to 10 decimals
  EXPECT_TRUE(MatrixNear(t, Eigen::Vector3d(0, 0.3, 0.6), 0));
}

TEST(PoseModels, MountWithZeroBodyIsTheMount) {
  MountPose model;
  model.camera_x = 1.5;
  const std::array<double, 5> mount = Mount(WorkedExamplePose());
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  model(mount.data(), kZeroBody.data(), &r, &t);
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose(), 1.5);
  EXPECT_TRUE(MatrixNear(r, g.rotation, 1e-15));
  EXPECT_TRUE(MatrixNear(t, Eigen::Vector3d(1.5, 0.3, 0.6), 0));
}

TEST(PoseModels, BodyMovesTheCameraAboutTheReferencePoint) {
  MountPose model;
  model.camera_x = 2.0;
  const std::array<double, 5> mount = {0, 0, 0, 0.2, 0.6};
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  // Heave and lateral translate the camera.
  const std::array<double, 5> shift = Body(0, 0, 0.1, 0, -0.05);
  model(mount.data(), shift.data(), &r, &t);
  EXPECT_TRUE(MatrixNear(r, CameraAxesInGround(), 0));
  EXPECT_TRUE(MatrixNear(t, Eigen::Vector3d(2.0, 0.15, 0.7), 1e-15));
  // Nose up by p about the point under the vehicle: the camera 2 m ahead rises by 2 sin p.
  const double p = 0.05;
  const std::array<double, 5> pitch = Body(p, 0, 0, 0, 0);
  model(mount.data(), pitch.data(), &r, &t);
  EXPECT_TRUE(MatrixNear(t,
                         Eigen::Vector3d(2 * std::cos(p) - 0.6 * std::sin(p), 0.2,
                                         2 * std::sin(p) + 0.6 * std::cos(p)),
                         1e-15));
  EXPECT_TRUE(MatrixNear(r, VehicleRotation(0.0, p, 0.0) * CameraAxesInGround(), 1e-15));
}

// =============================================================================================
// LinePointResidual
// =============================================================================================

TEST(LinePointResidual, Shape) {
  const CostPtr per_frame(
      LinePointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(), kProbePixel, 1.0));
  ExpectShape(*per_frame, 1, {4, 3, 1, 4});
  const CostPtr mount(
      LinePointResidual<MountPose>::Create({}, Eigen::Vector3d::UnitX(), kProbePixel, 1.0));
  ExpectShape(*mount, 1, {5, 5, 1, 4});
}

// Every printed pixel against every printed line: 0 for a pixel of a point on the line, the
// printed line's value up to the sign derived above otherwise.
TEST(LinePointResidual, PerFrameMatchesTheWorkedExample) {
  const PerFrameBlocks b = PerFrame(WorkedExamplePose());
  for (const PrintedLine& line : kPrintedLines) {
    for (const PrintedPoint& point : kPrintedPoints) {
      SCOPED_TRACE(::testing::Message()
                   << "line Y = " << line.offset << ", ground point " << point.ground.transpose());
      const CostPtr cost(
          LinePointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(), point.pixel, 1.0));
      const double r =
          Evaluate1(*cost, {b.quaternion.data(), b.centre.data(), &line.offset, kWorkedIntrinsics});
      if (point.ground.y() == line.offset) {
        EXPECT_NEAR(r, 0.0, kPrintedTol);
      } else {
        const double sign =
            ExpectedLinePointSign(line.offset, Eigen::Vector3d::UnitX(), point.ground);
        EXPECT_NEAR(r, sign * std::abs(line.At(point.pixel)), kPrintedTol);
      }
    }
  }
  // Spelled out for the brief's example: ground (3, 0.5) lies left of Y = 0 (+w side), so its
  // residual is minus the printed expression, about -70.4 px.
  const CostPtr cost(LinePointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(),
                                                             kPrintedPoints[3].pixel, 1.0));
  const double zero = 0.0;
  const double r =
      Evaluate1(*cost, {b.quaternion.data(), b.centre.data(), &zero, kWorkedIntrinsics});
  EXPECT_NEAR(r, -kPrintedLines[1].At(kPrintedPoints[3].pixel), kPrintedTol);
  EXPECT_LT(r, -70.0);
}

TEST(LinePointResidual, SigmaWhitens) {
  const PerFrameBlocks b = PerFrame(WorkedExamplePose());
  const double offset = 0.0;
  const Blocks blocks = {b.quaternion.data(), b.centre.data(), &offset, kWorkedIntrinsics};
  const Eigen::Vector2d pixel = kPrintedPoints[3].pixel;
  const CostPtr one(
      LinePointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(), pixel, 1.0));
  const CostPtr half(
      LinePointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(), pixel, 0.5));
  EXPECT_DOUBLE_EQ(Evaluate1(*half, blocks), 2.0 * Evaluate1(*one, blocks));
}

// Against the library's ImageOfGroundLine / SignedDistanceToLine for seeded random poses, line
// directions and ground points: same magnitude, sign(a - w.P) as derived above.
TEST(LinePointResidual, PerFrameAgreesWithImageOfGroundLine) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Matrix3d K = WorkedExampleK();
  int checked = 0;
  for (int trial = 0; trial < 50; ++trial) {
    GroundPose pose = groundcal::testing::RandomPose(rng);
    pose.x = -2.0 + 4.0 * unit(rng);
    const GroundFromCamera g = GroundFromCamera::FromPose(pose);
    const PerFrameBlocks b = PerFrame(pose, *pose.x);
    const double alpha = -40.0 + 80.0 * unit(rng);
    const Eigen::Vector3d u = Direction(alpha);
    const Eigen::Vector3d w = Eigen::Vector3d::UnitZ().cross(u);
    const double offset = -2.0 + 4.0 * unit(rng);
    // A ground point beside the line, 3..30 m ahead of the camera's foot along it.
    const double side = (unit(rng) < 0.5 ? -1.0 : 1.0) * (0.1 + 2.0 * unit(rng));
    const double along = u.dot(g.translation) + 3.0 + 27.0 * unit(rng);
    const Eigen::Vector3d ground3 = (offset + side) * w + along * u;
    const Eigen::Vector2d ground = ground3.head<2>();
    const auto pixel = ProjectGroundPoint(K, g, ground);
    if (!pixel) continue;
    const double expected = SignedDistanceToLine(ImageOfGroundLine(K, g, u, offset), *pixel);
    const CostPtr cost(LinePointResidual<PerFramePose>::Create({}, u, *pixel, 1.0));
    const double r =
        Evaluate1(*cost, {b.quaternion.data(), b.centre.data(), &offset, kWorkedIntrinsics});
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    EXPECT_NEAR(std::abs(r), std::abs(expected), 1e-9 * (1.0 + std::abs(expected)));
    EXPECT_EQ(r > 0 ? 1.0 : -1.0, ExpectedLinePointSign(offset, u, ground));
    ++checked;
  }
  EXPECT_GT(checked, 40);
}

TEST(LinePointResidual, MountWithZeroBodyMatchesTheWorkedExample) {
  const std::array<double, 5> mount = Mount(WorkedExamplePose());
  // Lines along X do not see the camera's X: camera_x 0 and 1.5 give the same numbers.
  for (double camera_x : {0.0, 1.5}) {
    MountPose model;
    model.camera_x = camera_x;
    for (const PrintedLine& line : kPrintedLines) {
      for (const PrintedPoint& point : kPrintedPoints) {
        SCOPED_TRACE(::testing::Message() << "camera_x " << camera_x << ", line Y = " << line.offset
                                          << ", point " << point.ground.transpose());
        const CostPtr cost(LinePointResidual<MountPose>::Create(model, Eigen::Vector3d::UnitX(),
                                                                point.pixel, 1.0));
        const double r =
            Evaluate1(*cost, {mount.data(), kZeroBody.data(), &line.offset, kWorkedIntrinsics});
        const double expected =
            point.ground.y() == line.offset
                ? 0.0
                : ExpectedLinePointSign(line.offset, Eigen::Vector3d::UnitX(), point.ground) *
                      std::abs(line.At(point.pixel));
        EXPECT_NEAR(r, expected, kPrintedTol);
      }
    }
  }
}

// A level mount, where LevelMountDistance gives the residual in closed form: heave raises the
// height, body lateral adds to the mount's, body pitch turns the camera about the point under the
// vehicle. Non-square intrinsics so that fx/fy and cx/cy cannot be swapped unnoticed.
TEST(LinePointResidual, MountBodyMotionMatchesHandFormula) {
  const double intrinsics[4] = {500.0, 450.0, 330.0, 250.0};
  const Eigen::Vector2d pixel(420.0, 340.0);
  const double offset = -1.0;
  const std::array<double, 5> mount = {0, 0, 0, 0.2, 0.6};
  struct Case {
    std::array<double, 5> body;
    double camera_x;
  };
  const Case cases[] = {
      {kZeroBody, 0.0},
      {Body(0, 0, 0.1, 0, 0), 0.0},   // heave 0.1: height 0.7
      {Body(0, 0, 0, 0, 0.2), 0.0},   // body lateral 0.2: lateral 0.4
      {Body(0.05, 0, 0, 0, 0), 2.0},  // nose up 0.05 rad, camera 2 m ahead
      {Body(-0.03, 0, 0.04, 0, -0.1), 1.0},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(::testing::Message()
                 << "body pitch " << c.body[kBodyPitch] << " heave " << c.body[kBodyHeave]
                 << " lateral " << c.body[kBodyLateral] << " camera_x " << c.camera_x);
    MountPose model;
    model.camera_x = c.camera_x;
    const CostPtr cost(
        LinePointResidual<MountPose>::Create(model, Eigen::Vector3d::UnitX(), pixel, 1.0));
    const double r = Evaluate1(*cost, {mount.data(), c.body.data(), &offset, intrinsics});
    const double expected =
        LevelMountDistance(c.body[kBodyPitch], c.body[kBodyHeave], c.body[kBodyLateral], c.camera_x,
                           mount[kMountLateral], mount[kMountHeight], offset, intrinsics, pixel);
    EXPECT_NEAR(r, expected, kHandTol);
  }
  // The first two cases by hand: b - a = 1.2, so n = (h, -1.2, 0) and the distance is
  // (h * 90 / 500 - 1.2 * 90 / 450) / hypot(h / 500, 1.2 / 450).
  const auto by_hand = [](double h) {
    return (h * 90.0 / 500.0 - 1.2 * 90.0 / 450.0) / std::hypot(h / 500.0, 1.2 / 450.0);
  };
  const CostPtr cost(
      LinePointResidual<MountPose>::Create({}, Eigen::Vector3d::UnitX(), pixel, 1.0));
  const std::array<double, 5> heave = Body(0, 0, 0.1, 0, 0);
  EXPECT_NEAR(Evaluate1(*cost, {mount.data(), kZeroBody.data(), &offset, intrinsics}), by_hand(0.6),
              kHandTol);
  EXPECT_NEAR(Evaluate1(*cost, {mount.data(), heave.data(), &offset, intrinsics}), by_hand(0.7),
              kHandTol);
}

// With body heave 0.1 the mount model is the per-frame pose 0.1 m higher, at any attitude.
TEST(LinePointResidual, MountHeaveEqualsPerFrameHeight) {
  const Eigen::Vector2d pixel = kPrintedPoints[3].pixel;
  const std::array<double, 5> mount = Mount(WorkedExamplePose());
  const std::array<double, 5> heave = Body(0, 0, 0.1, 0, 0);
  GroundPose higher = WorkedExamplePose();
  higher.height += 0.1;
  const PerFrameBlocks b = PerFrame(higher);
  const CostPtr by_mount(
      LinePointResidual<MountPose>::Create({}, Eigen::Vector3d::UnitX(), pixel, 1.0));
  const CostPtr by_frame(
      LinePointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(), pixel, 1.0));
  for (const PrintedLine& line : kPrintedLines) {
    const double r_mount =
        Evaluate1(*by_mount, {mount.data(), heave.data(), &line.offset, kWorkedIntrinsics});
    const double r_frame = Evaluate1(
        *by_frame, {b.quaternion.data(), b.centre.data(), &line.offset, kWorkedIntrinsics});
    EXPECT_NEAR(r_mount, r_frame, kHandTol);
    // ... and not the value at the unraised height.
    EXPECT_GT(std::abs(r_mount - std::copysign(line.At(pixel), r_mount)), 0.1);
  }
}

TEST(LinePointResidual, PerFrameGradients) {
  const PerFrameBlocks b = PerFrame(ProbePose(), kProbeX);
  const CostPtr cost(
      LinePointResidual<PerFramePose>::Create({}, kProbeDirection, kProbePixel, kProbeSigma));
  const ceres::QuaternionManifold quaternion;
  EXPECT_TRUE(
      GradientsMatch(*cost, {b.quaternion.data(), b.centre.data(), &kProbeOffset, kProbeIntrinsics},
                     {&quaternion, nullptr, nullptr, nullptr}));
}

TEST(LinePointResidual, MountGradients) {
  MountPose model;
  model.camera_x = kProbeCameraX;
  const CostPtr cost(
      LinePointResidual<MountPose>::Create(model, kProbeDirection, kProbePixel, kProbeSigma));
  EXPECT_TRUE(GradientsMatch(
      *cost, {kProbeMount.data(), kProbeBody.data(), &kProbeOffset, kProbeIntrinsics},
      {nullptr, nullptr, nullptr, nullptr}));
}

// The camera looks along +Y and down by atan(1/2), from (0, 0.3, 0.6): its optical axis
// (0, 2, -1)/sqrt(5) is normal to the plane through the centre and the line Y = 0, which is then
// the focal plane, and the line's image is the line at infinity (l0 = l1 = 0 up to rounding).
// The residual must stay finite (a large distance), Evaluate must return true, and the Jacobians
// must be finite, so that a solver passing near this pose can go on.
TEST(LinePointResidual, LineInTheFocalPlaneIsFinite) {
  GroundPose pose;
  pose.yaw = 90.0;
  pose.pitch = -std::atan(0.5) * kRadToDeg;
  pose.height = 0.6;
  pose.lateral = 0.3;
  const GroundFromCamera g = GroundFromCamera::FromPose(pose);
  ASSERT_TRUE(MatrixNear(g.rotation.col(2), Eigen::Vector3d(0, 2, -1).normalized(), 1e-15));
  const PerFrameBlocks b = PerFrame(pose);
  const double offset = 0.0;
  const CostPtr cost(LinePointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(),
                                                             Eigen::Vector2d(300, 200), 0.5));
  const Evaluation e = EvaluateWithJacobians(
      *cost, {b.quaternion.data(), b.centre.data(), &offset, kWorkedIntrinsics});
  EXPECT_TRUE(e.returned);
  EXPECT_TRUE(e.AllFinite());
  e.Record("per_frame");
  EXPECT_GT(e.MaxAbsResidual(), 1e6);  // "far from the line at infinity"

  MountPose model;
  const std::array<double, 5> mount = Mount(pose);
  const CostPtr mount_cost(LinePointResidual<MountPose>::Create(model, Eigen::Vector3d::UnitX(),
                                                                Eigen::Vector2d(300, 200), 0.5));
  const Evaluation m = EvaluateWithJacobians(
      *mount_cost, {mount.data(), kZeroBody.data(), &offset, kWorkedIntrinsics});
  EXPECT_TRUE(m.returned);
  EXPECT_TRUE(m.AllFinite());
  m.Record("mount");
}

// The camera on the ground, on the line itself: t - a w = 0, so n = 0 exactly and the line has
// no image at all. The 1e-300 guard of SignedPixelDistance keeps 0/0 out.
TEST(LinePointResidual, CameraOnTheLineIsFinite) {
  GroundPose pose = WorkedExamplePose();
  pose.height = 0.0;
  const PerFrameBlocks b = PerFrame(pose);
  const double offset = pose.lateral;
  const CostPtr cost(LinePointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(),
                                                             Eigen::Vector2d(300, 200), 1.0));
  const Evaluation e = EvaluateWithJacobians(
      *cost, {b.quaternion.data(), b.centre.data(), &offset, kWorkedIntrinsics});
  EXPECT_TRUE(e.returned);
  EXPECT_TRUE(e.AllFinite());
  e.Record("per_frame");
}

// =============================================================================================
// SlopeResidual
// =============================================================================================

TEST(SlopeResidual, Shape) {
  const CostPtr per_frame(SlopeResidual<PerFramePose>::Create(
      {}, Eigen::Vector3d::UnitX(), kProbePixel, kProbeVanishingPoint, 1));
  ExpectShape(*per_frame, 1, {4, 3, 1, 4});
  const CostPtr mount(SlopeResidual<MountPose>::Create({}, Eigen::Vector3d::UnitX(), kProbePixel,
                                                       kProbeVanishingPoint, 1));
  ExpectShape(*mount, 1, {5, 5, 1, 4});
}

// Measured vanishing point = the true one, which lies on every predicted line: l0 vx + l1 vy =
// -l2, so the slope residual is the line-point residual, l . p~ / |(l0, l1)|.
TEST(SlopeResidual, TrueVanishingPointGivesTheLinePointDistance) {
  const PerFrameBlocks b = PerFrame(WorkedExamplePose());
  const std::array<double, 5> mount = Mount(WorkedExamplePose());
  for (const PrintedLine& line : kPrintedLines) {
    for (const PrintedPoint& point : kPrintedPoints) {
      SCOPED_TRACE(::testing::Message()
                   << "line Y = " << line.offset << ", ground point " << point.ground.transpose());
      const double expected =
          point.ground.y() == line.offset
              ? 0.0
              : ExpectedLinePointSign(line.offset, Eigen::Vector3d::UnitX(), point.ground) *
                    std::abs(line.At(point.pixel));
      const CostPtr per_frame(SlopeResidual<PerFramePose>::Create(
          {}, Eigen::Vector3d::UnitX(), point.pixel, kWorkedVanishingPixel, 1.0));
      EXPECT_NEAR(Evaluate1(*per_frame, {b.quaternion.data(), b.centre.data(), &line.offset,
                                         kWorkedIntrinsics}),
                  expected, kPrintedTol);
      const CostPtr by_mount(SlopeResidual<MountPose>::Create(
          {}, Eigen::Vector3d::UnitX(), point.pixel, kWorkedVanishingPixel, 1.0));
      EXPECT_NEAR(
          Evaluate1(*by_mount, {mount.data(), kZeroBody.data(), &line.offset, kWorkedIntrinsics}),
          expected, kPrintedTol);
    }
  }
}

// The pixel of ground (10, 0), on the line Y = 0, with the measured vanishing point moved off the
// line. The functor's unit normal of that line is minus the printed (a, b) (see the sign
// derivation), so moving the vanishing point by 5 px along the printed normal moves the point
// +5 px from the line through it; moving it along the line changes nothing; sigma 0.5 doubles.
TEST(SlopeResidual, ShiftedVanishingPoint) {
  const PerFrameBlocks b = PerFrame(WorkedExamplePose());
  const double offset = 0.0;
  const Blocks blocks = {b.quaternion.data(), b.centre.data(), &offset, kWorkedIntrinsics};
  const Eigen::Vector2d normal = kPrintedLines[1].abc.head<2>();
  const Eigen::Vector2d along(normal.y(), -normal.x());
  const Eigen::Vector2d pixel = kPrintedPoints[1].pixel;
  const auto slope = [&](const Eigen::Vector2d& vp, double sigma) {
    const CostPtr cost(
        SlopeResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(), pixel, vp, sigma));
    return Evaluate1(*cost, blocks);
  };
  EXPECT_NEAR(slope(kWorkedVanishingPixel + 5.0 * normal, 1.0), 5.0, kPrintedTol);
  EXPECT_NEAR(slope(kWorkedVanishingPixel - 5.0 * normal, 1.0), -5.0, kPrintedTol);
  EXPECT_NEAR(slope(kWorkedVanishingPixel + 30.0 * along, 1.0), 0.0, kPrintedTol);
  EXPECT_NEAR(slope(kWorkedVanishingPixel + 5.0 * normal, 0.5), 10.0, 2 * kPrintedTol);
  const Eigen::Vector2d vp = kWorkedVanishingPixel + Eigen::Vector2d(3, -7);
  EXPECT_DOUBLE_EQ(slope(vp, 0.5), 2.0 * slope(vp, 1.0));
}

TEST(SlopeResidual, PerFrameGradients) {
  const PerFrameBlocks b = PerFrame(ProbePose(), kProbeX);
  const CostPtr cost(SlopeResidual<PerFramePose>::Create({}, kProbeDirection, kProbePixel,
                                                         kProbeVanishingPoint, kProbeSigma));
  const ceres::QuaternionManifold quaternion;
  EXPECT_TRUE(
      GradientsMatch(*cost, {b.quaternion.data(), b.centre.data(), &kProbeOffset, kProbeIntrinsics},
                     {&quaternion, nullptr, nullptr, nullptr}));
}

TEST(SlopeResidual, MountGradients) {
  MountPose model;
  model.camera_x = kProbeCameraX;
  const CostPtr cost(SlopeResidual<MountPose>::Create(model, kProbeDirection, kProbePixel,
                                                      kProbeVanishingPoint, kProbeSigma));
  EXPECT_TRUE(GradientsMatch(
      *cost, {kProbeMount.data(), kProbeBody.data(), &kProbeOffset, kProbeIntrinsics},
      {nullptr, nullptr, nullptr, nullptr}));
}

// As for the line-point residual: the line's image is the line at infinity.
TEST(SlopeResidual, LineInTheFocalPlaneIsFinite) {
  GroundPose pose;
  pose.yaw = 90.0;
  pose.pitch = -std::atan(0.5) * kRadToDeg;
  pose.height = 0.6;
  pose.lateral = 0.3;
  const PerFrameBlocks b = PerFrame(pose);
  const double offset = 0.0;
  const CostPtr cost(SlopeResidual<PerFramePose>::Create(
      {}, Eigen::Vector3d::UnitX(), Eigen::Vector2d(300, 200), Eigen::Vector2d(320, 100), 0.5));
  const Evaluation e = EvaluateWithJacobians(
      *cost, {b.quaternion.data(), b.centre.data(), &offset, kWorkedIntrinsics});
  EXPECT_TRUE(e.returned);
  EXPECT_TRUE(e.AllFinite());
  e.Record("per_frame");
}

// =============================================================================================
// VanishingPointResidual
// =============================================================================================

TEST(VanishingPointResidual, Shape) {
  const CostPtr per_frame(VanishingPointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(),
                                                                       kProbeVanishingPoint, 1));
  ExpectShape(*per_frame, 2, {4, 3, 4});
  const CostPtr mount(VanishingPointResidual<MountPose>::Create({}, Eigen::Vector3d::UnitX(),
                                                                kProbeVanishingPoint, 1));
  ExpectShape(*mount, 2, {5, 5, 4});
}

// The printed vanishing point gives (0, 0); a measured (300, 200) gives the printed point minus
// (300, 200); sigma 0.5 doubles. By hand: R_gc^T X is R_gc's first row, (0.01594, -0.17377,
// 0.98466), and (320 + 480 * 0.01594 / 0.98466, 240 - 480 * 0.17377 / 0.98466) = (327.77, 155.29).
TEST(VanishingPointResidual, PerFrameMatchesTheWorkedExample) {
  const PerFrameBlocks b = PerFrame(WorkedExamplePose());
  const Blocks blocks = {b.quaternion.data(), b.centre.data(), kWorkedIntrinsics};
  const auto residual = [&](const Eigen::Vector2d& measured, double sigma) {
    const CostPtr cost(VanishingPointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(),
                                                                    measured, sigma));
    const std::vector<double> r = Evaluate(*cost, blocks);
    return Eigen::Vector2d(r[0], r[1]);
  };
  EXPECT_TRUE(
      MatrixNear(residual(kWorkedVanishingPixel, 1.0), Eigen::Vector2d::Zero(), kPrintedTol));
  EXPECT_TRUE(MatrixNear(residual(Eigen::Vector2d(300, 200), 1.0),
                         Eigen::Vector2d(27.7687706698, -44.7079706131), kPrintedTol));
  EXPECT_TRUE(MatrixNear(residual(Eigen::Vector2d(300, 200), 0.5),
                         Eigen::Vector2d(2 * 27.7687706698, 2 * -44.7079706131), 2 * kPrintedTol));
  const Eigen::Vector2d r1 = residual(Eigen::Vector2d(300, 200), 1.0);
  const Eigen::Vector2d r2 = residual(Eigen::Vector2d(300, 200), 0.5);
  EXPECT_DOUBLE_EQ(r2.x(), 2.0 * r1.x());
  EXPECT_DOUBLE_EQ(r2.y(), 2.0 * r1.y());
  // The centre does not enter.
  const PerFrameBlocks moved = PerFrame(WorkedExamplePose(), 4.0);
  const CostPtr cost(VanishingPointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(),
                                                                  kWorkedVanishingPixel, 1.0));
  const std::array<double, 3> centre = {4.0, -2.0, 3.0};
  EXPECT_EQ(Evaluate(*cost, {moved.quaternion.data(), centre.data(), kWorkedIntrinsics}),
            Evaluate(*cost, blocks));
}

// Level mount, fx 500, fy 450, cx 330, cy 250, direction X. By hand (N^T v = (-v_y, -v_z, v_x)):
// - body heading psi: R^T X = N^T Rz(-psi) X = (sin psi, 0, cos psi): (cx + fx tan psi, cy);
// - body pitch p: R^T X = N^T Ry(-p)^T X = N^T (cos p, 0, -sin p) = (0, sin p, cos p):
//   (cx, cy + fy tan p);
// - mount yaw psi and body pitch p: R^T X = N^T Rz(-psi) (cos p, 0, -sin p)
//   = (sin psi cos p, sin p, cos psi cos p): (cx + fx tan psi, cy + fy tan p / cos psi), which
//   pins the order R_body R_mount (the other order gives (cx + fx tan psi / cos p, cy + fy tan p));
// - mount pitch 0.1 and body pitch -0.1 cancel; heave, lateral and camera_x do not move it.
TEST(VanishingPointResidual, MountMatchesHandValues) {
  const double intrinsics[4] = {500.0, 450.0, 330.0, 250.0};
  const double psi = 0.1, p = 0.1;
  struct Case {
    std::array<double, 5> mount;
    std::array<double, 5> body;
    Eigen::Vector2d expected;
  };
  const Case cases[] = {
      {{0, 0, 0, 0.2, 0.6}, kZeroBody, Eigen::Vector2d(330, 250)},
      {{0, 0, 0, 0.2, 0.6}, Body(0, 0, 0, psi, 0), Eigen::Vector2d(330 + 500 * std::tan(psi), 250)},
      {{0, 0, 0, 0.2, 0.6}, Body(p, 0, 0, 0, 0), Eigen::Vector2d(330, 250 + 450 * std::tan(p))},
      {{0.3, 0, 0, 0.2, 0.6},
       Body(p, 0, 0, 0, 0),
       Eigen::Vector2d(330 + 500 * std::tan(0.3), 250 + 450 * std::tan(p) / std::cos(0.3))},
      {{0, 0.1, 0, 0.2, 0.6}, Body(-0.1, 0, 0, 0, 0), Eigen::Vector2d(330, 250)},
      {{0, 0, 0, 0.2, 0.6}, Body(0, 0, 0.3, 0, -0.4), Eigen::Vector2d(330, 250)},
  };
  for (double camera_x : {0.0, 2.0}) {
    MountPose model;
    model.camera_x = camera_x;
    const CostPtr cost(VanishingPointResidual<MountPose>::Create(model, Eigen::Vector3d::UnitX(),
                                                                 Eigen::Vector2d::Zero(), 1.0));
    for (const Case& c : cases) {
      SCOPED_TRACE(::testing::Message() << "expected " << c.expected.transpose());
      const std::vector<double> r = Evaluate(*cost, {c.mount.data(), c.body.data(), intrinsics});
      EXPECT_TRUE(MatrixNear(Eigen::Vector2d(r[0], r[1]), c.expected, kHandTol));
    }
  }
  // Mount = worked example, zero body: the printed vanishing point.
  const std::array<double, 5> mount = Mount(WorkedExamplePose());
  const CostPtr cost(VanishingPointResidual<MountPose>::Create({}, Eigen::Vector3d::UnitX(),
                                                               kWorkedVanishingPixel, 1.0));
  const std::vector<double> r =
      Evaluate(*cost, {mount.data(), kZeroBody.data(), kWorkedIntrinsics});
  EXPECT_TRUE(MatrixNear(Eigen::Vector2d(r[0], r[1]), Eigen::Vector2d::Zero(), kPrintedTol));
}

TEST(VanishingPointResidual, PerFrameGradients) {
  const PerFrameBlocks b = PerFrame(ProbePose(), kProbeX);
  const CostPtr cost(VanishingPointResidual<PerFramePose>::Create(
      {}, kProbeDirection, kProbeVanishingPoint, kProbeSigma));
  const ceres::QuaternionManifold quaternion;
  // The centre does not enter: its Jacobian must be exactly zero.
  EXPECT_TRUE(GradientsMatch(*cost, {b.quaternion.data(), b.centre.data(), kProbeIntrinsics},
                             {&quaternion, nullptr, nullptr}, /*independent=*/{1}));
}

TEST(VanishingPointResidual, MountGradients) {
  MountPose model;
  model.camera_x = kProbeCameraX;
  const CostPtr cost(VanishingPointResidual<MountPose>::Create(model, kProbeDirection,
                                                               kProbeVanishingPoint, kProbeSigma));
  EXPECT_TRUE(GradientsMatch(*cost, {kProbeMount.data(), kProbeBody.data(), kProbeIntrinsics},
                             {nullptr, nullptr, nullptr}));
}

// The ground direction parallel to the image plane: the vanishing point is at infinity. The
// functor must return true with finite residuals and Jacobians (a large distance, from the 1e-9
// depth floor of VanishingPixel), so that the solver can go on.
TEST(VanishingPointResidual, DirectionParallelToTheImagePlaneIsFinite) {
  // Per-frame camera looking straight down: X is in the image plane.
  GroundPose down = WorkedExamplePose();
  down.yaw = 0.0;
  down.roll = 0.0;
  down.pitch = -90.0;
  const PerFrameBlocks b = PerFrame(down);
  const CostPtr per_frame(VanishingPointResidual<PerFramePose>::Create({}, Eigen::Vector3d::UnitX(),
                                                                       kWorkedVanishingPixel, 1.0));
  const Evaluation e =
      EvaluateWithJacobians(*per_frame, {b.quaternion.data(), b.centre.data(), kWorkedIntrinsics});
  EXPECT_TRUE(e.returned);
  EXPECT_TRUE(e.AllFinite());
  e.Record("looking_down");
  EXPECT_GT(e.MaxAbsResidual(), 1e6);

  // The same rotation with (R^T X)_z exactly 0 rather than cos(90 deg) ~ 6e-17: R_gc =
  // [[0, -1, 0], [-1, 0, 0], [0, 0, -1]], the half turn about (1, -1, 0), is the unnormalised
  // quaternion (0, 1, -1, 0), which QuaternionToRotation (it divides by |q|^2) turns into exact
  // entries.
  const std::array<double, 4> q = {0.0, 1.0, -1.0, 0.0};
  {
    Eigen::Matrix3d r;
    Eigen::Vector3d t;
    PerFramePose()(q.data(), b.centre.data(), &r, &t);
    ASSERT_TRUE(MatrixNear(r, VehicleRotation(0.0, -kPi / 2, 0.0) * CameraAxesInGround(), 1e-15));
    ASSERT_EQ(r(0, 2), 0.0);
  }
  const Evaluation exact_e =
      EvaluateWithJacobians(*per_frame, {q.data(), b.centre.data(), kWorkedIntrinsics});
  EXPECT_TRUE(exact_e.returned);
  EXPECT_TRUE(exact_e.AllFinite());
  exact_e.Record("looking_down_exact");

  // Mount yawed 90 deg: the camera looks along +Y, X is across the image.
  MountPose model;
  const std::array<double, 5> mount = {kPi / 2, 0, 0, 0.3, 0.6};
  const CostPtr by_mount(VanishingPointResidual<MountPose>::Create(model, Eigen::Vector3d::UnitX(),
                                                                   kWorkedVanishingPixel, 1.0));
  const Evaluation m =
      EvaluateWithJacobians(*by_mount, {mount.data(), kZeroBody.data(), kWorkedIntrinsics});
  EXPECT_TRUE(m.returned);
  EXPECT_TRUE(m.AllFinite());
  m.Record("mount_yaw_90");
  EXPECT_GT(m.MaxAbsResidual(), 1e6);
}

// =============================================================================================
// LineSpacingPrior
// =============================================================================================

TEST(LineSpacingPrior, NominalWhiteningAndJacobian) {
  const CostPtr cost(LineSpacingPrior::Create(1.22, 0.01));
  ExpectShape(*cost, 1, {1, 1});
  const double prev = -1.22, next = 0.0, next_off = 0.05;
  EXPECT_NEAR(Evaluate1(*cost, {&prev, &next}), 0.0, 1e-15);
  // (0.05 - (-1.22) - 1.22) / 0.01 = 5.
  EXPECT_NEAR(Evaluate1(*cost, {&prev, &next_off}), 5.0, 1e-12);
  const CostPtr one(LineSpacingPrior::Create(1.22, 1.0));
  const CostPtr half(LineSpacingPrior::Create(1.22, 0.5));
  EXPECT_DOUBLE_EQ(Evaluate1(*half, {&prev, &next_off}), 2.0 * Evaluate1(*one, {&prev, &next_off}));
  // Linear: d/dprev = -1/sigma, d/dnext = +1/sigma, exactly.
  const Evaluation e = EvaluateWithJacobians(*cost, {&prev, &next_off});
  ASSERT_TRUE(e.returned);
  EXPECT_EQ(e.jacobians[0][0], -100.0);
  EXPECT_EQ(e.jacobians[1][0], 100.0);
}

TEST(LineSpacingPrior, Gradients) {
  const CostPtr cost(LineSpacingPrior::Create(1.22, 0.01));
  const double prev = -1.1, next = 0.3;
  EXPECT_TRUE(GradientsMatch(*cost, {&prev, &next}, {nullptr, nullptr}));
}

// =============================================================================================
// RandomWalkWeights
// =============================================================================================

TEST(RandomWalkWeights, NominalAndSwitchedOff) {
  // dt = 0.04 s: sqrt(dt) = 0.2, so w = 1 / (0.2 sigma).
  const std::array<double, 5> w = RandomWalkWeights({0.01, 0.02, 0.0, 0.5, -1.0}, 0.04);
  EXPECT_NEAR(w[0], 500.0, 1e-9);
  EXPECT_NEAR(w[1], 250.0, 1e-9);
  EXPECT_EQ(w[2], 0.0);  // sigma 0: not smoothed
  EXPECT_NEAR(w[3], 10.0, 1e-12);
  EXPECT_EQ(w[4], 0.0);  // a negative sigma is treated as "off", too
  // Four times the interval, half the weight.
  const std::array<double, 5> w4 = RandomWalkWeights({0.01, 0.02, 0.0, 0.5, -1.0}, 0.16);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(w4[i], 0.5 * w[i], 1e-12 * w[i]);
}

// =============================================================================================
// PoseTemporalResidual
// =============================================================================================

GroundPose PoseWith(double yaw, double pitch, double roll, double height, double lateral) {
  GroundPose p;
  p.yaw = yaw;
  p.pitch = pitch;
  p.roll = roll;
  p.height = height;
  p.lateral = lateral;
  return p;
}

TEST(PoseTemporalResidual, Nominal) {
  const std::array<double, 5> weights = {1, 2, 3, 4, 5};
  const CostPtr cost(PoseTemporalResidual::Create(weights));
  ExpectShape(*cost, 5, {4, 3, 4, 3});
  // Yaw +0.2 deg, pitch -0.1 deg, roll +0.3 deg, height +0.01 m, lateral -0.02 m, each times its
  // weight; the centres' X (5 and -3 m) does not enter.
  const PerFrameBlocks b0 = PerFrame(PoseWith(1.0, -10.0, 0.5, 0.6, 0.3), 5.0);
  const PerFrameBlocks b1 = PerFrame(PoseWith(1.2, -10.1, 0.8, 0.61, 0.28), -3.0);
  const std::vector<double> r = Evaluate(
      *cost, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()});
  const Eigen::Matrix<double, 5, 1> expected =
      (Eigen::Matrix<double, 5, 1>() << 0.2 * kDegToRad, 2 * -0.1 * kDegToRad, 3 * 0.3 * kDegToRad,
       4 * 0.01, 5 * -0.02)
          .finished();
  // The quaternion round trip and YawPitchRoll cost ~1e-16 rad; the height and lateral
  // differences carry the rounding of 0.61 - 0.6.
  EXPECT_TRUE(MatrixNear(Eigen::Map<const Eigen::Matrix<double, 5, 1>>(r.data()), expected, 1e-12));

  // q and -q are the same rotation.
  PerFrameBlocks flipped = b1;
  for (double& c : flipped.quaternion) c = -c;
  const std::vector<double> r_flipped = Evaluate(
      *cost,
      {b0.quaternion.data(), b0.centre.data(), flipped.quaternion.data(), flipped.centre.data()});
  EXPECT_TRUE(
      MatrixNear(Eigen::Map<const Eigen::Matrix<double, 5, 1>>(r_flipped.data()), expected, 1e-12));

  // A weight of 0 switches its component off.
  const CostPtr off(PoseTemporalResidual::Create({0, 2, 0, 4, 0}));
  const std::vector<double> r_off = Evaluate(
      *off, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()});
  EXPECT_EQ(r_off[0], 0.0);
  EXPECT_EQ(r_off[2], 0.0);
  EXPECT_EQ(r_off[4], 0.0);
  EXPECT_NEAR(r_off[1], expected[1], 1e-12);
  EXPECT_NEAR(r_off[3], expected[3], 1e-12);
}

// Yaw 179 deg then -179 deg is a 2 deg turn, not -358 deg.
TEST(PoseTemporalResidual, YawWrapsAcross180) {
  const CostPtr cost(PoseTemporalResidual::Create({1, 1, 1, 1, 1}));
  const PerFrameBlocks b0 = PerFrame(PoseWith(179.0, -10.0, 0.5, 0.6, 0.3));
  const PerFrameBlocks b1 = PerFrame(PoseWith(-179.0, -10.0, 0.5, 0.6, 0.3));
  const std::vector<double> forward = Evaluate(
      *cost, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()});
  EXPECT_NEAR(forward[0], 2.0 * kDegToRad, 1e-12);
  const std::vector<double> back = Evaluate(
      *cost, {b1.quaternion.data(), b1.centre.data(), b0.quaternion.data(), b0.centre.data()});
  EXPECT_NEAR(back[0], -2.0 * kDegToRad, 1e-12);
  for (int i = 1; i < 5; ++i) {
    EXPECT_NEAR(forward[i], 0.0, 1e-12);
    EXPECT_NEAR(back[i], 0.0, 1e-12);
  }
}

TEST(PoseTemporalResidual, Gradients) {
  const CostPtr cost(PoseTemporalResidual::Create({30, 40, 50, 60, 70}));
  const ceres::QuaternionManifold quaternion;
  const std::vector<const ceres::Manifold*> manifolds = {&quaternion, nullptr, &quaternion,
                                                         nullptr};
  const PerFrameBlocks b0 = PerFrame(ProbePose(), kProbeX);
  const PerFrameBlocks b1 = PerFrame(PoseWith(3.4, -11.5, 2.3, 1.13, -0.37), kProbeX + 0.5);
  EXPECT_TRUE(GradientsMatch(
      *cost, {b0.quaternion.data(), b0.centre.data(), b1.quaternion.data(), b1.centre.data()},
      manifolds));
  // Across the +-180 deg seam of atan2: each frame's yaw jumps by 2 pi under the checker's steps,
  // the wrapped difference does not, so the residual is smooth there and the derivatives hold.
  const PerFrameBlocks c0 = PerFrame(PoseWith(179.5, -12.0, 2.0, 1.1, -0.4));
  const PerFrameBlocks c1 = PerFrame(PoseWith(-179.6, -11.5, 2.3, 1.13, -0.37));
  EXPECT_TRUE(GradientsMatch(
      *cost, {c0.quaternion.data(), c0.centre.data(), c1.quaternion.data(), c1.centre.data()},
      manifolds));
}

// =============================================================================================
// BodyTemporalResidual
// =============================================================================================

TEST(BodyTemporalResidual, NominalAndGradients) {
  const std::array<double, 5> weights = {10, 20, 30, 40, 50};
  const CostPtr cost(BodyTemporalResidual::Create(weights));
  ExpectShape(*cost, 5, {5, 5});
  const std::array<double, 5> b0 = {0.01, -0.02, 0.03, 0.1, -0.2};
  const std::array<double, 5> b1 = {0.015, -0.01, 0.01, 0.12, -0.25};
  // weights * (b1 - b0) = (10 * 0.005, 20 * 0.01, 30 * -0.02, 40 * 0.02, 50 * -0.05).
  const std::vector<double> r = Evaluate(*cost, {b0.data(), b1.data()});
  const std::vector<double> expected = {0.05, 0.2, -0.6, 0.8, -2.5};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r[i], expected[i], 1e-12) << "component " << i;
  // A weight of 0 switches its component off.
  const CostPtr off(BodyTemporalResidual::Create({10, 0, 30, 0, 50}));
  const std::vector<double> r_off = Evaluate(*off, {b0.data(), b1.data()});
  EXPECT_EQ(r_off[1], 0.0);
  EXPECT_EQ(r_off[3], 0.0);
  EXPECT_NEAR(r_off[2], -0.6, 1e-12);
  // Linear, so exact Jacobians -diag(w), +diag(w); the probe checks them numerically too.
  const Evaluation e = EvaluateWithJacobians(*cost, {b0.data(), b1.data()});
  ASSERT_TRUE(e.returned);
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      EXPECT_EQ(e.jacobians[0][5 * i + j], i == j ? -weights[i] : 0.0);
      EXPECT_EQ(e.jacobians[1][5 * i + j], i == j ? weights[i] : 0.0);
    }
  }
  EXPECT_TRUE(GradientsMatch(*cost, {b0.data(), b1.data()}, {nullptr, nullptr}));
}

// =============================================================================================
// MotionPrior
// =============================================================================================

TEST(MotionPrior, NominalAndGradients) {
  // weights 1 / sigma: pitch, roll 0.01 rad, heave 0.02 m, heading and lateral off.
  const std::array<double, 5> weights = {100, 100, 50, 0, 0};
  const CostPtr cost(MotionPrior::Create(weights));
  ExpectShape(*cost, 5, {5});
  const std::array<double, 5> body = {0.01, -0.02, 0.03, 0.1, -0.2};
  const std::vector<double> r = Evaluate(*cost, {body.data()});
  const std::vector<double> expected = {1.0, -2.0, 1.5, 0.0, 0.0};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r[i], expected[i], 1e-12) << "component " << i;
  // Zero body, zero residual; half the sigma, twice the residual.
  EXPECT_EQ(Evaluate(*cost, {kZeroBody.data()}), std::vector<double>(5, 0.0));
  const CostPtr doubled(MotionPrior::Create({200, 200, 100, 0, 0}));
  const std::vector<double> r2 = Evaluate(*doubled, {body.data()});
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(r2[i], 2.0 * r[i]);
  EXPECT_TRUE(GradientsMatch(*cost, {body.data()}, {nullptr}));
}

// ---- GroundPointResidual ----------------------------------------------------------------------

TEST(GroundPointResidual, Shape) {
  const CostPtr per_frame(
      GroundPointResidual<PerFramePose>::Create({}, Eigen::Vector2d(5, 0.5), kProbePixel, 1));
  ExpectShape(*per_frame, 2, {4, 3, 4});
  const CostPtr mount(
      GroundPointResidual<MountPose>::Create({}, Eigen::Vector2d(5, 0.5), kProbePixel, 1));
  ExpectShape(*mount, 2, {5, 5, 4});
}

// By hand: a level camera (yaw, pitch, roll 0) at height 1.3 m over the origin sees the ground
// point (X, Y) = (5, 0.5) at camera coordinates (-Y, h, X) = (-0.5, 1.3, 5), so at the pixel
// (330 - 500 * 0.5 / 5, 250 + 470 * 1.3 / 5) = (280, 372.2) with intrinsics (500, 470, 330, 250).
// Observed at (283, 370) with sigma 0.5, the residual is ((280 - 283), (372.2 - 370)) / 0.5.
TEST(GroundPointResidual, LevelCameraMatchesHandValues) {
  const double intrinsics[4] = {500.0, 470.0, 330.0, 250.0};
  GroundPose level;
  level.height = 1.3;
  const Eigen::Vector2d ground(5.0, 0.5), observed(283.0, 370.0);
  const Eigen::Vector2d expected((280.0 - 283.0) / 0.5, (372.2 - 370.0) / 0.5);
  const PerFrameBlocks b = PerFrame(level);
  const CostPtr per_frame(GroundPointResidual<PerFramePose>::Create({}, ground, observed, 0.5));
  const std::vector<double> r =
      Evaluate(*per_frame, {b.quaternion.data(), b.centre.data(), intrinsics});
  EXPECT_TRUE(MatrixNear(Eigen::Vector2d(r[0], r[1]), expected, kHandTol));
  // The mount model with the body at rest is the same camera.
  const std::array<double, 5> mount = Mount(level);
  const CostPtr on_mount(GroundPointResidual<MountPose>::Create({}, ground, observed, 0.5));
  const std::vector<double> m = Evaluate(*on_mount, {mount.data(), kZeroBody.data(), intrinsics});
  EXPECT_TRUE(MatrixNear(Eigen::Vector2d(m[0], m[1]), expected, kHandTol));
  // Moving the camera 1 m forward brings the point to 4 m: (330 - 62.5, 250 + 152.75).
  PerFrameBlocks ahead = b;
  ahead.centre[0] = 1.0;
  const std::vector<double> a =
      Evaluate(*per_frame, {ahead.quaternion.data(), ahead.centre.data(), intrinsics});
  EXPECT_TRUE(MatrixNear(Eigen::Vector2d(a[0], a[1]),
                         Eigen::Vector2d((267.5 - 283.0) / 0.5, (402.75 - 370.0) / 0.5), kHandTol));
}

// Zero at the projection of the worked example's pose (ProjectGroundPoint), for points near and
// far, left and right.
TEST(GroundPointResidual, PerFrameAgreesWithProjectGroundPoint) {
  const GroundPose pose = WorkedExamplePose();
  const PerFrameBlocks b = PerFrame(pose, 0.4);
  const GroundFromCamera g = GroundFromCamera::FromPose(pose, 0.4);
  for (const Eigen::Vector2d& ground : {Eigen::Vector2d(3, -1.22), Eigen::Vector2d(6, 0.61),
                                        Eigen::Vector2d(20, 1.22), Eigen::Vector2d(2.5, 0)}) {
    const auto pixel = ProjectGroundPoint(WorkedExampleK(), g, ground);
    ASSERT_TRUE(pixel.has_value());
    const CostPtr cost(GroundPointResidual<PerFramePose>::Create({}, ground, *pixel, 0.3));
    const std::vector<double> r =
        Evaluate(*cost, {b.quaternion.data(), b.centre.data(), kWorkedIntrinsics});
    EXPECT_TRUE(MatrixNear(Eigen::Vector2d(r[0], r[1]), Eigen::Vector2d::Zero(), kHandTol))
        << ground.transpose();
  }
}

TEST(GroundPointResidual, PerFrameGradients) {
  const PerFrameBlocks b = PerFrame(ProbePose(), kProbeX);
  const CostPtr cost(GroundPointResidual<PerFramePose>::Create({}, Eigen::Vector2d(6.0, 0.8),
                                                               kProbePixel, kProbeSigma));
  const ceres::QuaternionManifold quaternion;
  EXPECT_TRUE(GradientsMatch(*cost, {b.quaternion.data(), b.centre.data(), kProbeIntrinsics},
                             {&quaternion, nullptr, nullptr}));
}

TEST(GroundPointResidual, MountGradients) {
  MountPose model;
  model.camera_x = kProbeCameraX;
  const CostPtr cost(GroundPointResidual<MountPose>::Create(model, Eigen::Vector2d(6.0, 0.8),
                                                            kProbePixel, kProbeSigma));
  EXPECT_TRUE(GradientsMatch(*cost, {kProbeMount.data(), kProbeBody.data(), kProbeIntrinsics},
                             {nullptr, nullptr, nullptr}));
}

// A point in the camera's focal plane: finite residuals and Jacobians (the 1e-9 depth floor).
TEST(GroundPointResidual, PointInTheFocalPlaneIsFinite) {
  GroundPose level;
  level.height = 1.3;
  const PerFrameBlocks b = PerFrame(level);
  const CostPtr cost(
      GroundPointResidual<PerFramePose>::Create({}, Eigen::Vector2d(0.0, 0.5), kProbePixel, 1.0));
  const Evaluation e =
      EvaluateWithJacobians(*cost, {b.quaternion.data(), b.centre.data(), kProbeIntrinsics});
  EXPECT_TRUE(e.returned);
  for (double v : e.residuals) EXPECT_TRUE(std::isfinite(v));
  for (const auto& j : e.jacobians) {
    for (double v : j) EXPECT_TRUE(std::isfinite(v));
  }
}

}  // namespace
}  // namespace groundcal::problems
