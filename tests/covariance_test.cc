// The covariance of the refinement (problems/covariance.h): the Schur complement that Refine()
// takes when no temporal prior chains the frames, against ceres::Covariance (SPARSE_QR of the
// whole Jacobian) on the same solved problem, block by block and in the sigma that Refine()
// reports; and which of the two Refine() takes.
//
// Tolerance 1e-8 of the correlation scale sqrt(C_ii C_jj): both are exact inverses of the same
// J^T J up to rounding. The problems here have condition numbers of ~1e4 to ~1e6 (the body's
// prior of ~1 deg against per-frame precisions of ~0.01 deg), so rounding leaves ~1e-10 or less;
// a wrong term (a dropped correction H_ee^-1 H_ef C_ff H_fe H_ee^-1, a wrong sign of the cross
// covariance, a block read in the wrong order) is of the size of the entries themselves.
#include "covariance.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fixtures/worked_example.h"
#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "pose_models.h"
#include "refine_problem.h"
#include "test_util.h"

namespace groundcal::problems {
namespace {

constexpr double kTol = 1e-8;

// A drive of `frames` frames of the worked example's lanes: the camera on the worked example's
// mount, the body moving a little (pitch, roll ~0.5 deg, heave ~1 cm, heading ~0.3 deg, lateral
// ~5 cm), 0.5 px of noise.
Dataset MountDrive(int frames, double offset_sigma, uint64_t seed) {
  Dataset d;
  d.camera = fixtures::WorkedExampleCamera();
  d.camera_x = 1.5;
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = fixtures::WorkedExampleOffsets();
  lanes.offset_sigma = offset_sigma;
  d.line_sets.push_back(lanes);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> distances;
  for (int k = 0; k < 15; ++k) distances.push_back(2.0 + 18.0 * k / 14.0);
  const GroundPose mount_pose = fixtures::WorkedExamplePose();
  double mount[5];
  for (const PoseParameter p : kAllPoseParameters) {
    const double v = Get(mount_pose, p);
    mount[MountIndex(p)] = IsAngle(p) ? v * kDegToRad : v;
  }
  const MountPose model{d.camera_x};
  for (int i = 0; i < frames; ++i) {
    double body[5];
    body[BodyIndex(PoseParameter::kYaw)] = 0.3 * kDegToRad * normal(rng);
    body[BodyIndex(PoseParameter::kPitch)] = 0.5 * kDegToRad * normal(rng);
    body[BodyIndex(PoseParameter::kRoll)] = 0.5 * kDegToRad * normal(rng);
    body[BodyIndex(PoseParameter::kHeight)] = 0.01 * normal(rng);
    body[BodyIndex(PoseParameter::kLateral)] = 0.05 * normal(rng);
    GroundFromCamera g;
    model(mount, body, &g.rotation, &g.translation);
    const GroundPose pose = g.ToPose();
    const LineSetView view =
        testing::SyntheticView(testing::WorkedExampleK(), 640, 480, pose, "lanes", 0.0,
                               lanes.offsets, distances, 0.5, &rng);
    Frame f;
    f.id = std::to_string(i);
    f.time = i / 10.0;
    for (size_t k = 0; k < view.points.size(); ++k) {
      LineObservation obs;
      obs.set = "lanes";
      obs.index = static_cast<int>(k);
      obs.points = view.points[k];
      f.lines.push_back(obs);
    }
    f.truth = pose;
    d.frames.push_back(f);
  }
  return d;
}

// Passes when every entry of a and b differs by at most tol sqrt(b_ii b_jj); prints both.
::testing::AssertionResult CovarianceNear(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                          double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols() || a.rows() != a.cols()) {
    return ::testing::AssertionFailure()
           << "shapes " << a.rows() << "x" << a.cols() << " and " << b.rows() << "x" << b.cols();
  }
  if (a.rows() == 0) return ::testing::AssertionFailure() << "empty";
  double worst = 0.0;
  for (int i = 0; i < a.rows(); ++i) {
    for (int j = 0; j < a.cols(); ++j) {
      const double scale = std::sqrt(std::abs(b(i, i) * b(j, j)));
      const double diff = std::abs(a(i, j) - b(i, j));
      if (scale == 0.0) {
        if (diff != 0.0) {
          return ::testing::AssertionFailure()
                 << "entry (" << i << ", " << j << ") of a held component: " << a(i, j) << " vs "
                 << b(i, j);
        }
        continue;
      }
      worst = std::max(worst, diff / scale);
    }
  }
  if (worst <= tol) return ::testing::AssertionSuccess() << "worst " << worst;
  std::ostringstream out;
  out << "worst relative difference " << worst << " > " << tol << "\nSchur:\n"
      << a << "\nceres::Covariance:\n"
      << b;
  return ::testing::AssertionFailure() << out.str();
}

// Solves `dataset` as Refine() does, up to the covariance (the problem refers to `d` and `o`,
// which must outlive it).
struct Solved {
  Solved(const Dataset& d, const RefineOptions& o) : problem(d, o) {
    SeedFrames(nullptr, &problem);
    SetWhitening(&problem);
    BuildProblem(&problem);
    SolveProblem(&problem);
  }
  RefineProblem problem;
};

void ExpectSchurMatchesCeres(const Dataset& dataset, const RefineOptions& options) {
  const Solved solved(dataset, options);
  JointCovariance schur, ceres;
  std::string error;
  ASSERT_EQ(SchurCovariance(solved.problem, &schur, &error), CovarianceStatus::kOk) << error;
  ASSERT_EQ(CeresCovariance(solved.problem, &ceres, &error), CovarianceStatus::kOk) << error;
  ASSERT_EQ(schur.frame_joint.size(), dataset.frames.size());
  ASSERT_EQ(ceres.frame_joint.size(), dataset.frames.size());
  if (options.model == RefineModel::kMount) {
    EXPECT_TRUE(CovarianceNear(schur.mount, ceres.mount, kTol)) << "mount";
    for (size_t i = 0; i < dataset.frames.size(); ++i) {
      // (mount 5, body 5), the mount-body cross terms included.
      EXPECT_TRUE(CovarianceNear(schur.frame_joint[i], ceres.frame_joint[i], kTol))
          << "frame " << i;
    }
  } else {
    for (size_t i = 0; i < dataset.frames.size(); ++i) {
      // ceres::Covariance is asked for the rotation and centre blocks alone: compare those.
      for (int start : {0, 3}) {
        EXPECT_TRUE(CovarianceNear(schur.frame_joint[i].block(start, start, 3, 3),
                                   ceres.frame_joint[i].block(start, start, 3, 3), kTol))
            << "frame " << i << ", block at " << start;
      }
    }
  }
}

RefineOptions MountOptions() {
  RefineOptions options;
  options.model = RefineModel::kMount;
  return options;
}

// The drive's covariance (every mount component observed, 30 frames) reads each frame's
// gradient with its body eliminated: a solver that stops a little short of the optimum leaves
// the bodies' gradients small but along the stiff directions they share with the mount, and the
// mount's own gradient alone would then turn into sigma many times too large. Moving every body
// off its optimum changes the eliminated gradients only at second order: the mount's sigma stays.
TEST(DriveCovariance, ReadsEachFramesGradientWithItsBodyEliminated) {
  RefineOptions options = MountOptions();
  options.heading_sigma = 0.5;
  options.lateral_sigma = 0.1;
  const Dataset dataset = MountDrive(30, 0.0, 6);
  Solved solved(dataset, options);
  const Uncertainty at_optimum = ComputeUncertainty(solved.problem, 1.0, CovarianceMethod::kAuto);
  ASSERT_TRUE(at_optimum.mount_sigma.has_value()) << at_optimum.mount_warning;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (FrameState& f : solved.problem.frames) {
    for (double& b : f.body) b += 2e-5 * normal(rng);  // radians and metres
  }
  const Uncertainty moved = ComputeUncertainty(solved.problem, 1.0, CovarianceMethod::kAuto);
  ASSERT_TRUE(moved.mount_sigma.has_value()) << moved.mount_warning;
  for (const PoseParameter q : kAllPoseParameters) {
    const double a = Get(*at_optimum.mount_sigma, q), b = Get(*moved.mount_sigma, q);
    EXPECT_NEAR(b, a, 0.05 * a) << PoseParameterName(q);
  }
}

// The defaults: heading and lateral without a prior, so mount yaw and lateral are held (zero
// rows and columns in both).
TEST(SchurCovariance, MatchesCeresCovarianceForTheMountModel) {
  ExpectSchurMatchesCeres(MountDrive(12, 0.0, 1), MountOptions());
}

// Every body component with a prior (all five mount components free), and the line offsets
// free: more shared columns than the mount's.
TEST(SchurCovariance, MatchesCeresCovarianceWithEverythingFree) {
  RefineOptions options = MountOptions();
  options.heading_sigma = 0.5;
  options.lateral_sigma = 0.1;
  options.estimate_offsets = true;
  ExpectSchurMatchesCeres(MountDrive(12, 0.01, 2), options);
}

// A rigid body (every body component held at 0 except heading and lateral).
TEST(SchurCovariance, MatchesCeresCovarianceForARigidBody) {
  RefineOptions options = MountOptions();
  options.body_pitch_sigma = 0.0;
  options.body_roll_sigma = 0.0;
  options.body_heave_sigma = 0.0;
  ExpectSchurMatchesCeres(MountDrive(12, 0.0, 3), options);
}

// The per-frame model with shared offsets: the frames' rotation (tangent) and centre blocks.
TEST(SchurCovariance, MatchesCeresCovarianceForPerFramePosesWithSharedOffsets) {
  RefineOptions options;
  options.estimate_offsets = true;
  ExpectSchurMatchesCeres(MountDrive(12, 0.01, 4), options);
}

// A temporal prior links consecutive bodies: the Schur complement does not apply, and Refine()
// takes ceres::Covariance.
TEST(SchurCovariance, DoesNotApplyWhenTemporalPriorsChainTheFrames) {
  RefineOptions options = MountOptions();
  options.temporal_sigma = {0.3, 0.6, 1.0, 0.015, 0.05};
  const Dataset dataset = MountDrive(8, 0.0, 5);
  const Solved solved(dataset, options);
  JointCovariance schur;
  std::string error;
  EXPECT_EQ(SchurCovariance(solved.problem, &schur, &error), CovarianceStatus::kNotApplicable);
  JointCovariance ceres;
  EXPECT_EQ(CeresCovariance(solved.problem, &ceres, &error), CovarianceStatus::kOk) << error;
}

// What Refine() reports: the sigma of the mount and of every frame, by the Schur complement
// (kAuto) and by ceres::Covariance (kCeres).
TEST(SchurCovariance, RefineReportsTheSameSigmaEitherWay) {
  const Dataset dataset = MountDrive(12, 0.0, 6);
  RefineOptions options = MountOptions();
  options.heading_sigma = 0.5;
  const Result schur = RefineWith(dataset, nullptr, options, "", CovarianceMethod::kAuto);
  const Result ceres = RefineWith(dataset, nullptr, options, "", CovarianceMethod::kCeres);
  const auto expect_near = [](const GroundPose& a, const GroundPose& b, const std::string& what) {
    for (const PoseParameter p : kAllPoseParameters) {
      if (std::isnan(Get(b, p))) {  // held: not observed either way
        EXPECT_TRUE(std::isnan(Get(a, p))) << what << " " << PoseParameterName(p);
        continue;
      }
      EXPECT_NEAR(Get(a, p), Get(b, p), kTol * Get(b, p)) << what << " " << PoseParameterName(p);
    }
  };
  ASSERT_TRUE(schur.mount_sigma.has_value());
  ASSERT_TRUE(ceres.mount_sigma.has_value());
  expect_near(*schur.mount_sigma, *ceres.mount_sigma, "mount");
  EXPECT_EQ(schur.mount_unobservable, std::vector<std::string>{"lateral"});
  // Held at its seed: its sigma is unknown (NaN), not 0, which claimed a perfect estimate.
  EXPECT_TRUE(std::isnan(schur.mount_sigma->lateral)) << schur.mount_sigma->lateral;
  EXPECT_TRUE(std::isnan(ceres.mount_sigma->lateral)) << ceres.mount_sigma->lateral;
  EXPECT_GT(schur.mount_sigma->yaw, 0.0);
  ASSERT_EQ(schur.frames.size(), ceres.frames.size());
  for (size_t i = 0; i < schur.frames.size(); ++i) {
    ASSERT_TRUE(schur.frames[i].sigma.has_value());
    ASSERT_TRUE(ceres.frames[i].sigma.has_value());
    expect_near(*schur.frames[i].sigma, *ceres.frames[i].sigma, "frame " + std::to_string(i));
    // The poses are the same solve.
    EXPECT_EQ(schur.frames[i].pose.pitch, ceres.frames[i].pose.pitch);
  }
}

// A variance that is not a finite number >= 0 (a NaN covariance scale from NaN residuals, a
// negative one from rounding) gives no sigma, with a warning saying why, never NaN (which makes
// the writer refuse the whole result) nor a sigma of 0 (which claims a perfect estimate).
TEST(Sigma, NaNOrNegativeVarianceGivesNoSigmaAndAWarning) {
  for (const RefineModel model : {RefineModel::kPerFrame, RefineModel::kMount}) {
    RefineOptions options;
    options.model = model;
    const Dataset dataset = MountDrive(6, 0.0, 7);
    const Solved solved(dataset, options);
    const Uncertainty good = ComputeUncertainty(solved.problem, 1.0, CovarianceMethod::kAuto);
    ASSERT_TRUE(good.frame_sigma[0].has_value());
    for (const double scale : {std::numeric_limits<double>::quiet_NaN(), -1.0}) {
      const std::string what =
          std::string(RefineModelName(model)) + ", scale " + std::to_string(scale);
      const Uncertainty u = ComputeUncertainty(solved.problem, scale, CovarianceMethod::kAuto);
      EXPECT_FALSE(u.mount_sigma.has_value()) << what;
      const Result result = MakeResult(solved.problem, NoiseEstimate(), u, "d");
      ASSERT_EQ(result.frames.size(), dataset.frames.size());
      for (const FrameResult& f : result.frames) {
        ASSERT_TRUE(f.ok) << what;
        EXPECT_FALSE(f.sigma.has_value()) << what;
        ASSERT_FALSE(f.warnings.empty()) << what;
        EXPECT_NE(f.warnings[0].find("sigma not reported"), std::string::npos) << f.warnings[0];
        EXPECT_NE(f.warnings[0].find("yaw"), std::string::npos) << f.warnings[0];
      }
      std::ostringstream out;
      EXPECT_NO_THROW(WriteResult(result, out)) << what;
      EXPECT_EQ(out.str().find("nan"), std::string::npos) << what;
      if (model == RefineModel::kMount) {
        EXPECT_NE(result.frames[0].warnings.back().find("mount sigma not reported"),
                  std::string::npos)
            << result.frames[0].warnings.back();
      }
    }
  }
}

// A frame whose pose went non-finite does not make the a-posteriori noise NaN.
TEST(Sigma, ANonFiniteFrameDoesNotSpoilTheNoiseEstimate) {
  RefineOptions options;
  const Dataset dataset = MountDrive(6, 0.0, 8);
  Solved solved(dataset, options);
  const ceres::Solver::Summary summary;
  const double before = EstimateNoise(solved.problem, summary).a_posteriori_sigma;
  ASSERT_TRUE(std::isfinite(before) && before > 0.0);
  solved.problem.frames[2].centre[2] = std::numeric_limits<double>::quiet_NaN();
  const NoiseEstimate noise = EstimateNoise(solved.problem, summary);
  EXPECT_TRUE(std::isfinite(noise.a_posteriori_sigma)) << noise.a_posteriori_sigma;
  EXPECT_TRUE(std::isfinite(noise.covariance_scale)) << noise.covariance_scale;
}

}  // namespace
}  // namespace groundcal::problems
