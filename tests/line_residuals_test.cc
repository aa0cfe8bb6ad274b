// The residuals of problems/line_residuals.h (LinePointResidual, LinePointsResidual,
// SlopeResidual, VanishingPointResidual) for both pose models: a nominal value worked out by hand
// or read from worked-example.md, the whitening, a ceres::GradientChecker probe (gradient_probe.h),
// and the degenerate geometry each has to survive.
//
// Tolerances: kHandTol (residual_blocks.h), kGradientTol (gradient_probe.h), and
// - kPrintedTol = 1e-7 px for values computed from the numbers printed in worked-example.md. They
//   carry 10 decimals, so each coefficient and pixel is off by <= 5e-11; a line expression
//   a*i + b*j + c with |i|, |j| < 400 then carries <= 5e-11 * (400 + 400 + 1) ~ 4e-8 px.
#include "line_residuals.h"

#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "gradient_probe.h"
#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/projection.h"
#include "pose_models.h"
#include "residual_blocks.h"
#include "test_util.h"

namespace groundcal::problems {
namespace {

using groundcal::testing::MatrixNear;
using groundcal::testing::WorkedExampleK;
using groundcal::testing::WorkedExamplePose;
using P = PoseParameter;

constexpr double kPrintedTol = 1e-7;

// ---- worked-example.md, as printed ---------------------------------------------------------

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
  const std::array<double, 5> mount = MountBlock(0, 0, 0, 0.6, 0.2);
  struct Case {
    std::array<double, 5> body;
    double camera_x;
  };
  const Case cases[] = {
      {kZeroBody, 0.0},
      {Body(0, 0, 0, 0.1, 0), 0.0},   // heave 0.1: height 0.7
      {Body(0, 0, 0, 0, 0.2), 0.0},   // body lateral 0.2: lateral 0.4
      {Body(0, 0.05, 0, 0, 0), 2.0},  // nose up 0.05 rad, camera 2 m ahead
      {Body(0, -0.03, 0, 0.04, -0.1), 1.0},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(::testing::Message()
                 << "body pitch " << c.body[BodyIndex(P::kPitch)] << " heave "
                 << c.body[BodyIndex(P::kHeight)] << " lateral " << c.body[BodyIndex(P::kLateral)]
                 << " camera_x " << c.camera_x);
    MountPose model;
    model.camera_x = c.camera_x;
    const CostPtr cost(
        LinePointResidual<MountPose>::Create(model, Eigen::Vector3d::UnitX(), pixel, 1.0));
    const double r = Evaluate1(*cost, {mount.data(), c.body.data(), &offset, intrinsics});
    const double expected = LevelMountDistance(
        c.body[BodyIndex(P::kPitch)], c.body[BodyIndex(P::kHeight)], c.body[BodyIndex(P::kLateral)],
        c.camera_x, mount[MountIndex(P::kLateral)], mount[MountIndex(P::kHeight)], offset,
        intrinsics, pixel);
    EXPECT_NEAR(r, expected, kHandTol);
  }
  // The first two cases by hand: b - a = 1.2, so n = (h, -1.2, 0) and the distance is
  // (h * 90 / 500 - 1.2 * 90 / 450) / hypot(h / 500, 1.2 / 450).
  const auto by_hand = [](double h) {
    return (h * 90.0 / 500.0 - 1.2 * 90.0 / 450.0) / std::hypot(h / 500.0, 1.2 / 450.0);
  };
  const CostPtr cost(
      LinePointResidual<MountPose>::Create({}, Eigen::Vector3d::UnitX(), pixel, 1.0));
  const std::array<double, 5> heave = Body(0, 0, 0, 0.1, 0);
  EXPECT_NEAR(Evaluate1(*cost, {mount.data(), kZeroBody.data(), &offset, intrinsics}), by_hand(0.6),
              kHandTol);
  EXPECT_NEAR(Evaluate1(*cost, {mount.data(), heave.data(), &offset, intrinsics}), by_hand(0.7),
              kHandTol);
}

// With body heave 0.1 the mount model is the per-frame pose 0.1 m higher, at any attitude.
TEST(LinePointResidual, MountHeaveEqualsPerFrameHeight) {
  const Eigen::Vector2d pixel = kPrintedPoints[3].pixel;
  const std::array<double, 5> mount = Mount(WorkedExamplePose());
  const std::array<double, 5> heave = Body(0, 0, 0, 0.1, 0);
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
// LinePointsResidual (a line's points in one block of three residuals)
// =============================================================================================

// The block is the points' per-point residuals compressed: half its squared norm is the points'
// weighted cost, and its gradient J^T r and Gauss-Newton matrix J^T J are the sums over the
// points of w_k r_k J_k and w_k J_k^T J_k (LinePointResidual's), with weights 1 and with the
// loss's weights rho'(r_k^2) from SetWeights (which returns sum_k rho(r_k^2)); RawResiduals are
// the per-point residuals. For both models and two sets of values.
template <typename Model>
void ExpectLineBlockIsItsPoints(const Model& model, const Blocks& first, const Blocks& second) {
  const std::vector<Eigen::Vector2d> pixels = {kProbePixel, Eigen::Vector2d(120.0, 410.0),
                                               Eigen::Vector2d(633.5, 201.25),
                                               Eigen::Vector2d(300.0, 330.0)};
  const ceres::CauchyLoss cauchy(0.8);
  const int n = static_cast<int>(pixels.size());
  for (const Blocks* blocks : {&first, &second}) {
    for (const ceres::LossFunction* loss : {static_cast<const ceres::LossFunction*>(nullptr),
                                            static_cast<const ceres::LossFunction*>(&cauchy)}) {
      SCOPED_TRACE(::testing::Message() << (blocks == &first ? "first" : "second") << " values, "
                                        << (loss ? "Cauchy weights" : "weights 1"));
      LinePointsResidual<Model> line(model, kProbeDirection, pixels, kProbeSigma);
      ExpectShape(line, 3, {Model::kBlockA, Model::kBlockB, 1, 4});
      const double robust_cost = line.SetWeights(blocks->data(), loss);
      const Evaluation e = EvaluateWithJacobians(line, *blocks);
      ASSERT_TRUE(e.returned);
      std::vector<double> raw(n);
      line.RawResiduals(blocks->data(), raw.data());
      EXPECT_EQ(line.points(), n);
      // The per-point reference: gradient, Gauss-Newton matrix and costs.
      const int columns = Model::kBlockA + Model::kBlockB + 1 + 4;
      Eigen::VectorXd g = Eigen::VectorXd::Zero(columns), g_ref = g;
      Eigen::MatrixXd h = Eigen::MatrixXd::Zero(columns, columns), h_ref = h;
      double cost_ref = 0.0, rho_ref = 0.0;
      for (int k = 0; k < n; ++k) {
        const CostPtr point(
            LinePointResidual<Model>::Create(model, kProbeDirection, pixels[k], kProbeSigma));
        const Evaluation p = EvaluateWithJacobians(*point, *blocks);
        ASSERT_TRUE(p.returned);
        const double r = p.residuals[0];
        EXPECT_NEAR(raw[k], r, 1e-9 * std::max(1.0, std::abs(r))) << "point " << k;
        double rho[3] = {r * r, 1.0, 0.0};
        if (loss) loss->Evaluate(r * r, rho);
        rho_ref += rho[0];
        cost_ref += rho[1] * r * r;
        Eigen::VectorXd j(columns);
        int c = 0;
        for (const auto& block : p.jacobians) {
          for (double v : block) j[c++] = v;
        }
        g_ref += rho[1] * r * j;
        h_ref += rho[1] * j * j.transpose();
      }
      Eigen::MatrixXd jac(3, columns);
      int c = 0;
      for (std::size_t b = 0; b < e.jacobians.size(); ++b) {
        const int size = line.parameter_block_sizes()[b];
        for (int i = 0; i < size; ++i, ++c) {
          for (int k = 0; k < 3; ++k) jac(k, c) = e.jacobians[b][k * size + i];
        }
      }
      const Eigen::Vector3d r(e.residuals[0], e.residuals[1], e.residuals[2]);
      g = jac.transpose() * r;
      h = jac.transpose() * jac;
      EXPECT_NEAR(robust_cost, rho_ref, 1e-9 * rho_ref);
      EXPECT_NEAR(r.squaredNorm(), cost_ref, 1e-9 * cost_ref);
      EXPECT_TRUE(MatrixNear(g, g_ref, 1e-9 * g_ref.cwiseAbs().maxCoeff())) << g.transpose() << "\n"
                                                                            << g_ref.transpose();
      EXPECT_TRUE(MatrixNear(h, h_ref, 1e-9 * h_ref.cwiseAbs().maxCoeff()));
      // Reweighting again reports the squared norm under the weights it replaces.
      double weighted = 0.0;
      EXPECT_NEAR(line.SetWeights(blocks->data(), loss, &weighted), rho_ref, 1e-9 * rho_ref);
      EXPECT_NEAR(weighted, cost_ref, 1e-9 * cost_ref);
    }
  }
}

TEST(LinePointsResidual, PerFrameIsItsPoints) {
  const PerFrameBlocks b = PerFrame(ProbePose(), kProbeX);
  GroundPose moved = ProbePose();
  moved.pitch += 1.5;
  moved.height += 0.2;
  const PerFrameBlocks c = PerFrame(moved, kProbeX);
  const double other_offset = kProbeOffset + 0.7;
  ExpectLineBlockIsItsPoints<PerFramePose>(
      {}, {b.quaternion.data(), b.centre.data(), &kProbeOffset, kProbeIntrinsics},
      {c.quaternion.data(), c.centre.data(), &other_offset, kProbeIntrinsics});
}

TEST(LinePointsResidual, MountIsItsPoints) {
  MountPose model;
  model.camera_x = kProbeCameraX;
  const std::array<double, 5> body = Body(0.01, -0.02, 0.015, 0.03, -0.05);
  const double intrinsics[4] = {kProbeIntrinsics[0] * 1.01, kProbeIntrinsics[1],
                                kProbeIntrinsics[2] + 3.0, kProbeIntrinsics[3]};
  ExpectLineBlockIsItsPoints<MountPose>(
      model, {kProbeMount.data(), kProbeBody.data(), &kProbeOffset, kProbeIntrinsics},
      {kProbeMount.data(), body.data(), &kProbeOffset, intrinsics});
}

// The nominal offset plus the shift block is the offset.
TEST(LinePointsResidual, NominalPlusShiftIsTheOffset) {
  MountPose model;
  model.camera_x = kProbeCameraX;
  const std::vector<Eigen::Vector2d> pixels = {kProbePixel, Eigen::Vector2d(120.0, 410.0)};
  const LinePointsResidual<MountPose> whole(model, kProbeDirection, pixels, kProbeSigma, 0.0);
  const LinePointsResidual<MountPose> split(model, kProbeDirection, pixels, kProbeSigma,
                                            kProbeOffset - 0.25);
  const double shift = 0.25;
  double r_whole[2], r_split[2];
  const double* whole_blocks[] = {kProbeMount.data(), kProbeBody.data(), &kProbeOffset,
                                  kProbeIntrinsics};
  const double* split_blocks[] = {kProbeMount.data(), kProbeBody.data(), &shift, kProbeIntrinsics};
  whole.RawResiduals(whole_blocks, r_whole);
  split.RawResiduals(split_blocks, r_split);
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(r_split[k], r_whole[k], 1e-9);
}

TEST(LinePointsResidual, MountGradients) {
  MountPose model;
  model.camera_x = kProbeCameraX;
  LinePointsResidual<MountPose> cost(
      model, kProbeDirection,
      {kProbePixel, Eigen::Vector2d(120.0, 410.0), Eigen::Vector2d(633.5, 201.25)}, kProbeSigma);
  const Blocks blocks = {kProbeMount.data(), kProbeBody.data(), &kProbeOffset, kProbeIntrinsics};
  EXPECT_TRUE(GradientsMatch(cost, blocks, {nullptr, nullptr, nullptr, nullptr}));
  const ceres::CauchyLoss cauchy(0.8);
  cost.SetWeights(blocks.data(), &cauchy);
  EXPECT_TRUE(GradientsMatch(cost, blocks, {nullptr, nullptr, nullptr, nullptr}));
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
      {MountBlock(0, 0, 0, 0.6, 0.2), kZeroBody, Eigen::Vector2d(330, 250)},
      {MountBlock(0, 0, 0, 0.6, 0.2), Body(psi, 0, 0, 0, 0),
       Eigen::Vector2d(330 + 500 * std::tan(psi), 250)},
      {MountBlock(0, 0, 0, 0.6, 0.2), Body(0, p, 0, 0, 0),
       Eigen::Vector2d(330, 250 + 450 * std::tan(p))},
      {MountBlock(0.3, 0, 0, 0.6, 0.2), Body(0, p, 0, 0, 0),
       Eigen::Vector2d(330 + 500 * std::tan(0.3), 250 + 450 * std::tan(p) / std::cos(0.3))},
      {MountBlock(0, 0.1, 0, 0.6, 0.2), Body(0, -0.1, 0, 0, 0), Eigen::Vector2d(330, 250)},
      {MountBlock(0, 0, 0, 0.6, 0.2), Body(0, 0, 0, 0.3, -0.4), Eigen::Vector2d(330, 250)},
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
  const std::array<double, 5> mount = MountBlock(kPi / 2, 0, 0, 0.6, 0.3);
  const CostPtr by_mount(VanishingPointResidual<MountPose>::Create(model, Eigen::Vector3d::UnitX(),
                                                                   kWorkedVanishingPixel, 1.0));
  const Evaluation m =
      EvaluateWithJacobians(*by_mount, {mount.data(), kZeroBody.data(), kWorkedIntrinsics});
  EXPECT_TRUE(m.returned);
  EXPECT_TRUE(m.AllFinite());
  m.Record("mount_yaw_90");
  EXPECT_GT(m.MaxAbsResidual(), 1e6);
}

}  // namespace
}  // namespace groundcal::problems
