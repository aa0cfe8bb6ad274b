// Tests of the OpenCV baselines: the static calibration from a simulated checkerboard session
// (cv::calibrateCamera and the fix_intrinsics cv::solvePnP variant) and the per-frame PnP on
// ground points (IPPE, ITERATIVE, SQPNP): exact on noise-free data, the errors they report, and
// the static pose's accuracy on the shipped noisy scenario.
#include "groundcal/baselines.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/pose.h"
#include "groundcal/result.h"
#include "groundcal/simulator.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::MaxDifference;
using testing::PoseDiff;
using testing::SourcePath;

Scenario LoadScenario(const std::string& name) {
  return ReadScenarioFile(SourcePath("datasets/scenarios/" + name + ".json"));
}

// The scenario with every source of noise switched off, and a short drive.
Scenario NoiseFree(Scenario s, int frames = 10) {
  s.observation.sigma_px = 0.0;
  s.observation.outlier_fraction = 0.0;
  s.observation.pixel_decimals.reset();
  for (LineSet& set : s.line_sets) set.offset_sigma = 0.0;
  if (s.checkerboard) s.checkerboard->sigma_px = 0.0;
  s.drive.frames = frames;
  return s;
}

// The pose of the camera at rest: the mount, at the dataset's camera_position.x (vehicle frame).
GroundPose RestPose(const Scenario& scenario, const Dataset& dataset) {
  GroundPose pose = scenario.mount.Pose();
  pose.x = dataset.camera_x;
  return pose;
}

std::string Describe(const PoseDiff& d) {
  std::ostringstream out;
  out << d.angle_deg << " deg, " << d.length_m << " m";
  return out.str();
}

// ---- static calibration -------------------------------------------------------------------

struct StaticCase {
  const char* scenario;
  bool fix_intrinsics;
  OpenCvDistortion distortion;
  // Tolerances on the pose, deg and m. 1e-6 everywhere except where cv::calibrateCamera
  // estimates distortion: it takes single-precision points (rounded by up to 6e-5 px on a
  // 1280 px image), and the distortion estimated from them moves the pose by 4e-6 to 7e-6 deg,
  // 2e-7 to 4e-7 m (measured over three seeds; more iterations or epsilon 0 change nothing).
  // X (the range to the board) is the number most correlated with the distortion (its bound
  // with the distortion estimated is 4 times that with it known, see StaticPoseSigma): 7e-7 m
  // measured with 5 coefficients, 2e-6 m with 8.
  double tolerance_deg;
  double tolerance_m;
  double tolerance_x_m;
};

std::ostream& operator<<(std::ostream& out, const StaticCase& c) {
  return out << c.scenario << (c.fix_intrinsics ? " solvePnP" : " calibrateCamera")
             << " distortion " << OpenCvDistortionName(c.distortion);
}

class StaticNoiseFree : public ::testing::TestWithParam<StaticCase> {};

// Noise-free board views give the mount (and the camera's X at rest) to the tolerance.
TEST_P(StaticNoiseFree, RecoversTheMount) {
  const StaticCase& param = GetParam();
  const Scenario scenario = NoiseFree(LoadScenario(param.scenario));
  const Dataset dataset = Simulate(scenario);
  ASSERT_TRUE(dataset.checkerboard);
  OpenCvStaticOptions options;
  options.fix_intrinsics = param.fix_intrinsics;
  options.distortion = param.distortion;
  OpenCvStaticCalibration calibration;
  const Result result = SolveOpenCvStatic(dataset, options, "noise-free", &calibration);

  const GroundPose truth = RestPose(scenario, dataset);
  const PoseDiff d = MaxDifference(calibration.pose, truth);
  ASSERT_TRUE(calibration.pose.x);
  const double dx = std::abs(*calibration.pose.x - *truth.x);
  std::cout << param << ": pose error " << Describe(d) << ", x " << dx << " m, rms "
            << calibration.rms_px << " px\n";
  EXPECT_LT(d.angle_deg, param.tolerance_deg);
  EXPECT_LT(d.length_m, param.tolerance_m);
  EXPECT_LT(dx, param.tolerance_x_m);
  EXPECT_LT(calibration.rms_px, 1e-4);  // float rounding of the corners for calibrateCamera
  // K is held by default; the distortion comes back close to the truth.
  EXPECT_EQ(calibration.camera.fx, dataset.camera.fx);
  EXPECT_EQ(calibration.camera.cy, dataset.camera.cy);
  ASSERT_EQ(calibration.camera.distortion.size(), dataset.camera.distortion.size());
  for (size_t i = 0; i < calibration.camera.distortion.size(); ++i) {
    // k2 and k3 are strongly correlated over a small field: the float rounding moves them
    // (seed 8608: 4e-5, 1.3e-4) while the image changes by < 1e-4 px.
    EXPECT_NEAR(calibration.camera.distortion[i], dataset.camera.distortion[i], 1e-3) << i;
  }

  EXPECT_EQ(result.method, "opencv_static");
  EXPECT_EQ(result.dataset, "noise-free");
  ASSERT_EQ(result.frames.size(), dataset.frames.size());
  EXPECT_EQ(result.summary.frames, static_cast<int>(dataset.frames.size()));
  EXPECT_EQ(result.summary.ok, static_cast<int>(dataset.frames.size()));
  EXPECT_EQ(result.summary.failed, 0);
  ASSERT_TRUE(result.mount);
  EXPECT_FALSE(result.mount->x);
  for (size_t i = 0; i < result.frames.size(); ++i) {
    const FrameResult& fr = result.frames[i];
    EXPECT_EQ(fr.id, dataset.frames[i].id);
    EXPECT_TRUE(fr.ok);
    EXPECT_FALSE(fr.pose.x) << "a calibration at rest does not observe the drive's X";
    EXPECT_EQ(MaxDifference(fr.pose, *result.mount).angle_deg, 0.0);
    EXPECT_EQ(MaxDifference(fr.pose, *result.mount).length_m, 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Scenarios, StaticNoiseFree,
    ::testing::Values(
        // The defaults: calibrateCamera, K held, the dataset's 5 coefficients estimated.
        StaticCase{"undulating_road", false, OpenCvDistortion::kEstimate, 2e-5, 1e-6, 1e-5},
        StaticCase{"undulating_road", false, OpenCvDistortion::kFixed, 1e-6, 1e-6, 1e-6},
        StaticCase{"undulating_road", true, OpenCvDistortion::kEstimate, 1e-6, 1e-6, 1e-6},
        // No distortion in the dataset: none estimated.
        StaticCase{"paper_track", false, OpenCvDistortion::kEstimate, 1e-6, 1e-6, 1e-6},
        StaticCase{"paper_track", true, OpenCvDistortion::kEstimate, 1e-6, 1e-6, 1e-6}));

// The other lengths of the distortion vector: 4 (k3 held at 0) and 8 (the rational model).
TEST(OpenCvStatic, DistortionModelsOfOtherLengths) {
  for (const std::vector<double>& distortion :
       {std::vector<double>{-0.08, 0.02, 0.0005, -0.0003},
        std::vector<double>{-0.08, 0.02, 0.0005, -0.0003, 0.001, 0.01, 0.0, 0.005}}) {
    Scenario scenario = NoiseFree(LoadScenario("undulating_road"), 1);
    scenario.camera.distortion = distortion;
    const Dataset dataset = Simulate(scenario);
    const OpenCvStaticCalibration c = CalibrateOpenCvStatic(dataset);
    const PoseDiff d = MaxDifference(c.pose, RestPose(scenario, dataset));
    std::cout << distortion.size() << " coefficients: pose error " << Describe(d) << ", x "
              << std::abs(*c.pose.x - dataset.camera_x) << " m\n";
    ASSERT_EQ(c.camera.distortion.size(), distortion.size());
    if (distortion.size() == 4) {
      EXPECT_EQ(c.intrinsics_sigma.size(), 8u);
    }
    // As for 5 coefficients: the float rounding of calibrateCamera's input limits it.
    EXPECT_LT(d.angle_deg, 2e-5);
    EXPECT_LT(d.length_m, 1e-6);
    EXPECT_LT(std::abs(*c.pose.x - dataset.camera_x), 1e-5);
  }
}

// The 1-sigma of (yaw, pitch, roll [deg], height, lateral, x [m]) of the static pose from
// corners with iid Gaussian noise of sigma_px (the Cramer-Rao bound): the Fisher information
// J^T J / sigma^2 of every view's extrinsics and, with `with_distortion`, of the distortion
// coefficients shared by all views (what calibrateCamera estimates with K held), at the true
// extrinsics (solvePnP on the noise-free corners); J from cv::projectPoints' Jacobians. Without
// distortion it is the bound of solvePnP on the reference view alone. The reference view's
// rvec, tvec covariance is carried to the pose numbers through FromBoardOnGround by central
// differences.
Eigen::Matrix<double, 6, 1> StaticPoseSigma(const Dataset& noise_free, double sigma_px,
                                            bool with_distortion) {
  const Checkerboard& board = *noise_free.checkerboard;
  std::vector<cv::Point3d> object;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.columns; ++c)
      object.emplace_back(c * board.square, r * board.square, 0);
  }
  const cv::Mat k = (cv::Mat_<double>(3, 3) << noise_free.camera.fx, 0, noise_free.camera.cx, 0,
                     noise_free.camera.fy, noise_free.camera.cy, 0, 0, 1);
  const cv::Mat distortion(noise_free.camera.distortion, true);
  const int n_dist = with_distortion ? static_cast<int>(noise_free.camera.distortion.size()) : 0;
  const int views = with_distortion ? static_cast<int>(board.views.size()) : 1;
  const int n_params = 6 * views + n_dist;
  const int rows = 2 * static_cast<int>(object.size());
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(rows * views, n_params);
  Eigen::Matrix<double, 6, 1> reference;
  for (int v = 0; v < views; ++v) {
    const int view = with_distortion ? v : board.reference_view;
    std::vector<cv::Point2d> image;
    for (const Eigen::Vector2d& p : board.views[static_cast<size_t>(view)]) {
      image.emplace_back(p.x(), p.y());
    }
    cv::Mat rvec, tvec;
    cv::solvePnP(object, image, k, distortion, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
    cv::solvePnPRefineLM(object, image, k, distortion, rvec, tvec);
    std::vector<cv::Point2d> projected;
    cv::Mat jacobian;  // 2N x (3 rvec, 3 tvec, fx, fy, cx, cy, distortion...)
    cv::projectPoints(object, rvec, tvec, k, distortion, projected, jacobian);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < 6; ++c) j(v * rows + r, 6 * v + c) = jacobian.at<double>(r, c);
      for (int c = 0; c < n_dist; ++c) {
        j(v * rows + r, 6 * views + c) = jacobian.at<double>(r, 10 + c);
      }
    }
    if (view == board.reference_view) {
      reference << rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2), tvec.at<double>(0),
          tvec.at<double>(1), tvec.at<double>(2);
    }
  }
  const Eigen::MatrixXd covariance = sigma_px * sigma_px * (j.transpose() * j).inverse();
  const int ref = with_distortion ? board.reference_view : 0;
  const Eigen::Matrix<double, 6, 6> extrinsics = covariance.block<6, 6>(6 * ref, 6 * ref);

  const auto pose = [&](const Eigen::Matrix<double, 6, 1>& e) {
    OpenCvExtrinsics x;
    x.rvec = e.head<3>();
    x.tvec = e.tail<3>();
    const GroundPose p = FromBoardOnGround(x, board.board_origin_on_ground).ToPose(true);
    Eigen::Matrix<double, 6, 1> out;
    out << p.yaw, p.pitch, p.roll, p.height, p.lateral, *p.x;
    return out;
  };
  Eigen::Matrix<double, 6, 6> a;
  const double step = 1e-7;
  for (int i = 0; i < 6; ++i) {
    Eigen::Matrix<double, 6, 1> plus = reference, minus = reference;
    plus(i) += step;
    minus(i) -= step;
    a.col(i) = (pose(plus) - pose(minus)) / (2 * step);
  }
  return (a * extrinsics * a.transpose()).diagonal().cwiseSqrt();
}

// The shipped scenario as it is: 20 views, corners with 0.1 px noise (rounded to 0.01 px, which
// adds 0.003 px RMS: negligible). Each pose number is held to 4 sigma of the Cramer-Rao bound
// of its method (StaticPoseSigma), and to the brief's 0.2 deg / 5 mm.
TEST(OpenCvStatic, NoisyBoardGivesTheMountClosely) {
  Scenario scenario = LoadScenario("undulating_road");
  scenario.drive.frames = 1;
  const Dataset dataset = Simulate(scenario);
  const Dataset noise_free = Simulate(NoiseFree(scenario, 1));
  const GroundPose truth = RestPose(scenario, dataset);
  for (bool fix : {false, true}) {
    const Eigen::Matrix<double, 6, 1> sigma =
        StaticPoseSigma(noise_free, scenario.checkerboard->sigma_px, /*with_distortion=*/!fix);
    OpenCvStaticOptions options;
    options.fix_intrinsics = fix;
    const OpenCvStaticCalibration c = CalibrateOpenCvStatic(dataset, options);
    Eigen::Matrix<double, 6, 1> error;
    error << c.pose.yaw - truth.yaw, c.pose.pitch - truth.pitch, c.pose.roll - truth.roll,
        c.pose.height - truth.height, c.pose.lateral - truth.lateral, *c.pose.x - *truth.x;
    std::cout << (fix ? "solvePnP" : "calibrateCamera")
              << " (yaw pitch roll deg, height lateral x m):\n  sigma " << sigma.transpose()
              << "\n  error " << error.transpose() << "\n  error / sigma "
              << error.cwiseQuotient(sigma).transpose() << "\n  rms " << c.rms_px << " px\n";
    for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(error(i)), 4 * sigma(i)) << i;
    const PoseDiff d = MaxDifference(c.pose, truth);
    EXPECT_LT(d.angle_deg, 0.2);
    EXPECT_LT(d.length_m, 0.005);
    EXPECT_LT(c.rms_px, 0.2);  // 0.1 px per coordinate: ~0.14 px per corner
  }
}

// OpenCV's full calibration (K free) on views that all lie in the ground plane: fx, fy, cx, cy
// are observed through the distortion alone, which is why K is held by default. Without noise
// it still lands near the truth (it starts there; 4e-4 deg, 4e-5 m off from the float rounding
// alone); with the shipped noise the standard deviation of cy is hundreds of pixels and the pose
// is 0.7 deg and 6 cm off.
TEST(OpenCvStatic, FreeIntrinsicsAreIllPosedOnTheGround) {
  Scenario scenario = LoadScenario("undulating_road");
  scenario.drive.frames = 1;
  OpenCvStaticOptions options;
  options.fix_focal_length = false;
  options.fix_principal_point = false;
  {
    const Scenario clean = NoiseFree(scenario, 1);
    const Dataset dataset = Simulate(clean);
    const OpenCvStaticCalibration c = CalibrateOpenCvStatic(dataset, options);
    const PoseDiff d = MaxDifference(c.pose, RestPose(clean, dataset));
    std::cout << "K free, noise-free: " << Describe(d) << ", fx " << c.camera.fx - dataset.camera.fx
              << " cy " << c.camera.cy - dataset.camera.cy << " px\n";
    EXPECT_LT(d.angle_deg, 0.01);
    EXPECT_LT(d.length_m, 1e-4);
  }
  const Dataset dataset = Simulate(scenario);
  const OpenCvStaticCalibration c = CalibrateOpenCvStatic(dataset, options);
  const PoseDiff d = MaxDifference(c.pose, RestPose(scenario, dataset));
  ASSERT_EQ(c.intrinsics_sigma.size(), 9u);
  std::cout << "K free, noisy: " << Describe(d) << "; sigma fx " << c.intrinsics_sigma[0] << " fy "
            << c.intrinsics_sigma[1] << " cx " << c.intrinsics_sigma[2] << " cy "
            << c.intrinsics_sigma[3] << " px\n";
  // The problem is so ill-conditioned that OpenCV's own numbers for it depend on the last bits
  // of its sums: sigma fy comes out as 470 px when this test runs alone and as 40 px after the
  // others (same inputs; presumably the heap layout changing OpenCV's vectorised sums). sigma cy
  // (~300 px) and the pose error (0.713 deg) are stable to 3 digits.
  EXPECT_GT(c.intrinsics_sigma[3], 100.0);
  EXPECT_GT(d.angle_deg, 0.2);
}

TEST(OpenCvStatic, NeedsACheckerboardSession) {
  Scenario scenario = NoiseFree(LoadScenario("paper_track"), 2);
  scenario.checkerboard.reset();
  const Dataset dataset = Simulate(scenario);
  try {
    SolveOpenCvStatic(dataset);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("checkerboard"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("opencv_static"), std::string::npos) << e.what();
  }
  OpenCvStaticOptions options;
  options.fix_intrinsics = true;
  EXPECT_THROW(CalibrateOpenCvStatic(dataset, options), InputError);
}

TEST(OpenCvStatic, RefusesAMalformedSession) {
  const Dataset good = Simulate(NoiseFree(LoadScenario("paper_track"), 1));
  {
    Dataset d = good;
    d.checkerboard->views[3].pop_back();
    try {
      CalibrateOpenCvStatic(d);
      FAIL() << "no InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("checkerboard.views[3].corners"), std::string::npos)
          << e.what();
    }
  }
  {
    Dataset d = good;
    d.checkerboard->reference_view = static_cast<int>(d.checkerboard->views.size());
    EXPECT_THROW(CalibrateOpenCvStatic(d), InputError);
  }
  {
    Dataset d = good;
    d.checkerboard->views.clear();
    EXPECT_THROW(CalibrateOpenCvStatic(d), InputError);
  }
}

TEST(OpenCvStatic, OptionsCheck) {
  OpenCvStaticOptions options;
  EXPECT_NO_THROW(options.Check());
  options.max_iterations = 0;
  EXPECT_THROW(options.Check(), InputError);
  options = OpenCvStaticOptions();
  options.epsilon = -1.0;
  EXPECT_THROW(options.Check(), InputError);
  EXPECT_EQ(ParseOpenCvDistortion("fixed"), OpenCvDistortion::kFixed);
  EXPECT_EQ(ParseOpenCvDistortion(OpenCvDistortionName(OpenCvDistortion::kEstimate)),
            OpenCvDistortion::kEstimate);
  EXPECT_THROW(ParseOpenCvDistortion("free"), InputError);
}

// With the distortion kept at the dataset's values, calibrateCamera leaves it unchanged.
TEST(OpenCvStatic, FixedDistortionIsKept) {
  Scenario scenario = LoadScenario("undulating_road");
  scenario.drive.frames = 1;
  const Dataset dataset = Simulate(scenario);
  OpenCvStaticOptions options;
  options.distortion = OpenCvDistortion::kFixed;
  const OpenCvStaticCalibration c = CalibrateOpenCvStatic(dataset, options);
  ASSERT_EQ(c.camera.distortion.size(), dataset.camera.distortion.size());
  for (size_t i = 0; i < c.camera.distortion.size(); ++i) {
    EXPECT_EQ(c.camera.distortion[i], dataset.camera.distortion[i]) << i;
  }
  EXPECT_EQ(c.view_rms_px.size(), dataset.checkerboard->views.size());
  EXPECT_EQ(c.intrinsics_sigma.size(), 4 + dataset.camera.distortion.size());
}

// ---- per-frame PnP -------------------------------------------------------------------------

class PnpNoiseFree : public ::testing::TestWithParam<PnpMethod> {};

// Noise-free ground points give every frame's truth, X included, to 1e-6 deg and m: on the
// paper's track (four markers, no distortion) and on the undulating road (distortion, a moving
// body, six markers).
TEST_P(PnpNoiseFree, RecoversEveryFrame) {
  Scenario track = NoiseFree(LoadScenario("paper_track"));
  Scenario road = NoiseFree(LoadScenario("undulating_road"));
  road.observation.markers = {{6.0, -1.75}, {6.0, 1.75}, {10.0, -1.75},
                              {10.0, 1.75}, {15.0, 0.0}, {20.0, 5.25}};
  for (const Scenario& scenario : {track, road}) {
    const Dataset dataset = Simulate(scenario);
    OpenCvPnpOptions options;
    options.method = GetParam();
    const Result result = SolveOpenCvPnp(dataset, options, scenario.name);
    EXPECT_EQ(result.method, std::string("opencv_pnp_") + PnpMethodName(GetParam()));
    ASSERT_EQ(result.frames.size(), dataset.frames.size());
    EXPECT_EQ(result.summary.failed, 0);
    PoseDiff worst;
    double worst_x = 0.0;
    for (size_t i = 0; i < result.frames.size(); ++i) {
      const FrameResult& fr = result.frames[i];
      ASSERT_TRUE(fr.ok) << fr.error;
      ASSERT_TRUE(fr.pose.x);
      const GroundPose& truth = *dataset.frames[i].truth;
      const PoseDiff d = MaxDifference(fr.pose, truth);
      worst.angle_deg = std::max(worst.angle_deg, d.angle_deg);
      worst.length_m = std::max(worst.length_m, d.length_m);
      worst_x = std::max(worst_x, std::abs(*fr.pose.x - *truth.x));
      ASSERT_TRUE(fr.rms_px);
      EXPECT_LT(*fr.rms_px, 1e-6);
    }
    std::cout << scenario.name << " " << result.method << ": worst " << Describe(worst) << ", x "
              << worst_x << " m\n";
    EXPECT_LT(worst.angle_deg, 1e-6);
    EXPECT_LT(worst.length_m, 1e-6);
    EXPECT_LT(worst_x, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, PnpNoiseFree,
                         ::testing::Values(PnpMethod::kIppe, PnpMethod::kIterative,
                                           PnpMethod::kSqpnp),
                         [](const ::testing::TestParamInfo<PnpMethod>& info) {
                           return std::string(PnpMethodName(info.param));
                         });

// A frame without enough ground points gets its error; the others are still solved.
TEST(OpenCvPnp, TooFewPointsIsAFrameError) {
  Dataset dataset = Simulate(NoiseFree(LoadScenario("paper_track"), 4));
  ASSERT_EQ(dataset.frames[1].ground_points.size(), 4u);
  dataset.frames[1].ground_points.pop_back();  // 3 left
  dataset.frames[2].ground_points.resize(2);
  dataset.frames[3].ground_points.clear();
  for (PnpMethod method : {PnpMethod::kIppe, PnpMethod::kIterative, PnpMethod::kSqpnp}) {
    OpenCvPnpOptions options;
    options.method = method;
    const Result result = SolveOpenCvPnp(dataset, options);
    ASSERT_EQ(result.frames.size(), 4u);
    EXPECT_TRUE(result.frames[0].ok) << result.frames[0].error;
    EXPECT_FALSE(result.frames[2].ok);
    EXPECT_FALSE(result.frames[3].ok);
    const std::string name = PnpResultMethod(method);
    EXPECT_EQ(result.frames[2].error, "frame 000002: 2 ground points, " + name + " needs " +
                                          std::to_string(PnpMinimumPoints(method)));
    EXPECT_EQ(result.frames[3].error, "frame 000003: 0 ground points, " + name + " needs " +
                                          std::to_string(PnpMinimumPoints(method)));
    if (method == PnpMethod::kSqpnp) {
      // Three points are SQPnP's minimum; they have up to four solutions, so only ask for one
      // that is finite and above the ground.
      EXPECT_TRUE(result.frames[1].ok) << result.frames[1].error;
      if (result.frames[1].ok) {
        EXPECT_GT(result.frames[1].pose.height, 0.0);
      }
      EXPECT_EQ(result.summary.ok, 2);
    } else {
      EXPECT_FALSE(result.frames[1].ok);
      EXPECT_EQ(result.frames[1].error, "frame 000001: 3 ground points, " + name + " needs 4");
      EXPECT_EQ(result.summary.ok, 1);
    }
    EXPECT_EQ(result.summary.failed, 4 - result.summary.ok);
  }
}

TEST(OpenCvPnp, CollinearPointsAreAFrameError) {
  Dataset dataset = Simulate(NoiseFree(LoadScenario("paper_track"), 2));
  for (GroundPointObservation& g : dataset.frames[0].ground_points) g.ground.y() = 0.61;
  for (PnpMethod method : {PnpMethod::kIppe, PnpMethod::kIterative, PnpMethod::kSqpnp}) {
    OpenCvPnpOptions options;
    options.method = method;
    const Result result = SolveOpenCvPnp(dataset, options);
    EXPECT_FALSE(result.frames[0].ok);
    EXPECT_NE(result.frames[0].error.find("collinear"), std::string::npos)
        << result.frames[0].error;
    EXPECT_TRUE(result.frames[1].ok) << result.frames[1].error;
  }
}

// Ground points seen as if the ground were above the camera: a pose below the ground, refused.
TEST(OpenCvPnp, CameraBelowTheGroundIsAFrameError) {
  Dataset dataset = Simulate(NoiseFree(LoadScenario("paper_track"), 1));
  // Mirror the image rows about cy (the camera's y -> -y). For points on Z = 0 that is the view
  // of the camera's mirror image in the ground plane (z -> -z in G leaves the points where they
  // are): PnP finds that camera, at height -h, and the frame is refused.
  for (GroundPointObservation& g : dataset.frames[0].ground_points) {
    g.pixel.y() = 2.0 * dataset.camera.cy - g.pixel.y();
  }
  for (PnpMethod method : {PnpMethod::kIppe, PnpMethod::kIterative, PnpMethod::kSqpnp}) {
    OpenCvPnpOptions options;
    options.method = method;
    const Result result = SolveOpenCvPnp(dataset, options);
    ASSERT_EQ(result.frames.size(), 1u);
    EXPECT_FALSE(result.frames[0].ok);
    EXPECT_EQ(result.frames[0].error, "frame 000000: " + std::string(PnpResultMethod(method)) +
                                          " put the camera below the ground (height -0.6 m)");
  }
}

TEST(OpenCvPnp, OptionsAndNames) {
  OpenCvPnpOptions options;
  EXPECT_NO_THROW(options.Check());
  options.min_spread = 0.0;
  EXPECT_THROW(options.Check(), InputError);
  for (PnpMethod method : {PnpMethod::kIppe, PnpMethod::kIterative, PnpMethod::kSqpnp}) {
    EXPECT_EQ(ParsePnpMethod(PnpMethodName(method)), method);
  }
  EXPECT_STREQ(PnpResultMethod(PnpMethod::kIppe), "opencv_pnp_ippe");
  EXPECT_STREQ(PnpResultMethod(PnpMethod::kIterative), "opencv_pnp_iterative");
  EXPECT_STREQ(PnpResultMethod(PnpMethod::kSqpnp), "opencv_pnp_sqpnp");
  EXPECT_THROW(ParsePnpMethod("epnp"), InputError);
}

}  // namespace
}  // namespace groundcal
