// calibration.yaml (calibration_file.h): read back with cv::FileStorage, as an OpenCV user loads
// it, and its matrix, quaternion and translation the same transform as the pose numbers; the
// per-frame model's median pose and its robust sigma.
#include "groundcal/calibration_file.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "groundcal/error.h"
#include "groundcal/pose.h"

namespace groundcal {
namespace {

Calibration Example() {
  Calibration c;
  c.model = "mount";
  c.pose_from = "mount";
  c.pose = GroundPose{1.2, -6.0, 0.7, 1.35, 0.4, std::nullopt};
  constexpr double kNotObserved = std::numeric_limits<double>::quiet_NaN();
  c.sigma = GroundPose{kNotObserved, 0.05, 0.04, 0.002, kNotObserved, std::nullopt};
  c.unobservable = {"yaw", "lateral"};
  c.camera_x = 1.8;
  c.camera.width = 1280;
  c.camera.height = 720;
  c.camera.fx = c.camera.fy = 1000.0;
  c.camera.cx = 641.5;
  c.camera.cy = 358.0;
  c.camera.distortion = {-0.12, 0.03, 0.0005, -0.0003};
  c.rms_px = 0.19;
  c.frames = 3;
  c.used = {"000000", "000002"};
  c.refused = {{"000001", "set lanes: fewer than 3 of its lines found"}};
  c.version = "0.1.0";
  c.command_line = "groundcal calibrate --images 'my frames' --out cal";
  return c;
}

TEST(CalibrationYaml, OpenCvReadsTheTransformAndTheIntrinsics) {
  const Calibration c = Example();
  cv::FileStorage fs(CalibrationYaml(c), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_EQ(static_cast<std::string>(fs["format"]), "groundcal-calibration");
  EXPECT_EQ(static_cast<int>(fs["version"]), 1);
  EXPECT_EQ(static_cast<std::string>(fs["command_line"]), c.command_line);
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["pose"]["pitch"]), -6.0);
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["pose"]["height"]), 1.35);
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["pose"]["x"]), 1.8);  // the camera's, no x of its own
  // The numbers held at their seed have no sigma: NaN, never 0 (an absent key reads as 0).
  EXPECT_FALSE(fs["sigma"]["yaw"].empty());
  EXPECT_TRUE(std::isnan(static_cast<double>(fs["sigma"]["yaw"])));
  EXPECT_TRUE(std::isnan(static_cast<double>(fs["sigma"]["lateral"])));
  EXPECT_FALSE(SigmaOf(c, PoseParameter::kYaw).has_value());
  // ... and the file says in words what that means and how to change it.
  const std::string text = CalibrationYaml(c);
  EXPECT_NE(text.find("# yaw and lateral are not observed: nothing in these frames tells them "
                      "apart from the vehicle's own motion, so they are held at their seed"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("--heading-sigma S"), std::string::npos) << text;
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["sigma"]["roll"]), 0.04);
  ASSERT_EQ(fs["unobservable"].size(), 2u);

  const GroundFromCamera g = GroundFromCamera::FromPose(c.pose, c.camera_x);
  cv::Mat m;
  fs["ground_from_camera"] >> m;
  ASSERT_EQ(m.rows, 4);
  ASSERT_EQ(m.cols, 4);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(m.at<double>(i, j), g.rotation(i, j), 1e-15);
    EXPECT_NEAR(m.at<double>(i, 3), g.translation(i), 1e-15);
  }
  EXPECT_EQ(m.at<double>(3, 3), 1.0);
  std::vector<double> q, t;
  fs["rotation_quaternion_wxyz"] >> q;
  fs["translation"] >> t;
  ASSERT_EQ(q.size(), 4u);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_GE(q[0], 0.0);
  const Eigen::Matrix3d from_q = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
  EXPECT_LT((from_q - g.rotation).norm(), 1e-12);
  EXPECT_LT((Eigen::Vector3d(t[0], t[1], t[2]) - g.translation).norm(), 1e-15);
  // A camera point on the optical axis lands ahead of the camera, below it: the matrix maps
  // camera coordinates to ground coordinates.
  const Eigen::Vector3d ahead = g.rotation * Eigen::Vector3d(0, 0, 10) + g.translation;
  EXPECT_GT(ahead.x(), 1.8 + 9.0);
  EXPECT_LT(ahead.z(), 1.35);

  cv::Mat k, d;
  fs["camera_matrix"] >> k;
  fs["distortion_coefficients"] >> d;
  EXPECT_EQ(static_cast<int>(fs["image_width"]), 1280);
  EXPECT_DOUBLE_EQ(k.at<double>(0, 2), 641.5);
  EXPECT_DOUBLE_EQ(k.at<double>(1, 1), 1000.0);
  ASSERT_EQ(d.total(), 4u);
  EXPECT_DOUBLE_EQ(d.at<double>(0, 0), -0.12);
  EXPECT_EQ(static_cast<int>(fs["frames_used"]), 2);
  ASSERT_EQ(fs["refused"].size(), 1u);
  EXPECT_EQ(static_cast<std::string>(fs["refused"][0]["id"]), "000001");
  EXPECT_EQ(static_cast<std::string>(fs["refused"][0]["reason"]), c.refused[0].second);
}

TEST(MedianPose, EachNumbersMedianAndItsRobustSpread) {
  std::vector<GroundPose> poses;
  for (const double pitch : {-6.0, -5.9, -6.1, -6.2, 40.0}) {  // one wild frame
    poses.push_back(GroundPose{1.0, pitch, 0.5, 1.3, 0.2, std::nullopt});
  }
  const auto [median, sigma] = MedianPose(poses);
  EXPECT_DOUBLE_EQ(median.pitch, -6.0);
  // |x - median| = 0, 0.1, 0.1, 0.2, 46: their median 0.1.
  EXPECT_NEAR(sigma.pitch, 1.4826 * 0.1 / std::sqrt(5.0), 1e-12);
  EXPECT_DOUBLE_EQ(median.height, 1.3);
  EXPECT_DOUBLE_EQ(sigma.height, 0.0);
  // An even count: the mean of the two middle values.
  poses.pop_back();
  EXPECT_NEAR(MedianPose(poses).first.pitch, -6.05, 1e-12);
  EXPECT_THROW(MedianPose({}), InputError);
}

// Yaw and roll wrap at +-180: a series about 180 has its median there, with the spread of the
// series, where a component-by-component median would give a number near 0 with a spread of
// about 180 deg (the roll of Bouguet's chessboard photographs: -30.7 +- 36 deg).
TEST(MedianPose, AnglesOnTheCircle) {
  std::vector<GroundPose> poses;
  const std::vector<double> yaws = {179.0, -179.5, 178.0, -178.0, 179.5, -177.0, 176.0};
  const std::vector<double> rolls = {-176.5, 174.1, -179.5, -166.7, 177.0, -170.0, 172.0};
  for (std::size_t k = 0; k < yaws.size(); ++k)
    poses.push_back(
        GroundPose{yaws[k], -40.0 - static_cast<double>(k), rolls[k], 0.5, 0.1, std::nullopt});
  const auto [median, sigma] = MedianPose(poses);
  // Unwrapped: 179, 180.5, 178, 182, 179.5, 183, 176: sorted, the middle one is 179.5.
  EXPECT_NEAR(median.yaw, 179.5, 1e-9);
  // |x - 179.5| = 0.5, 1, 1.5, 2.5, 0, 3.5, 3.5: their median 1.5.
  EXPECT_NEAR(sigma.yaw, 1.4826 * 1.5 / std::sqrt(7.0), 1e-9);
  // Rolls unwrapped: 183.5, 174.1, 180.5, 193.3, 177, 190, 172: the middle one 180.5, which is
  // -179.5 once wrapped back.
  EXPECT_NEAR(median.roll, -179.5, 1e-9);
  EXPECT_LT(sigma.roll, 10.0 / std::sqrt(7.0));
  EXPECT_NEAR(median.pitch, -43.0, 1e-12);  // no wrap: the plain median
  // The same series turned by any whole number of turns, or shifted to about 0, gives the same
  // median (wrapped) and the same spread.
  for (const double shift : {-180.0, 360.0, 90.0}) {
    std::vector<GroundPose> turned = poses;
    for (GroundPose& p : turned) p.yaw = std::remainder(p.yaw + shift, 360.0);
    const auto [m, s] = MedianPose(turned);
    EXPECT_NEAR(std::remainder(m.yaw - (179.5 + shift), 360.0), 0.0, 1e-9) << shift;
    EXPECT_NEAR(s.yaw, sigma.yaw, 1e-9) << shift;
  }
}

TEST(CalibrationYaml, TheSelfCheck) {
  Calibration c = Example();
  {
    cv::FileStorage fs(CalibrationYaml(c), cv::FileStorage::READ | cv::FileStorage::MEMORY);
    EXPECT_TRUE(fs["model_fits"].empty());  // not checked: not said
  }
  c.checked = true;
  c.per_frame_rms_px = 0.15;
  c.problem = "the frames do not share one mount: residual 113.65 px against 0.15 px per frame";
  c.model_choice = "the per-frame model";
  cv::FileStorage fs(CalibrationYaml(c), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  EXPECT_EQ(static_cast<int>(fs["model_fits"]), 0);
  EXPECT_EQ(static_cast<std::string>(fs["model_problem"]), c.problem);
  EXPECT_EQ(static_cast<std::string>(fs["model_choice"]), c.model_choice);
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["per_frame_rms_px"]), 0.15);
  c.problem.clear();
  cv::FileStorage fits(CalibrationYaml(c), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  EXPECT_EQ(static_cast<int>(fits["model_fits"]), 1);
  EXPECT_TRUE(fits["model_problem"].empty());
}

}  // namespace
}  // namespace groundcal
