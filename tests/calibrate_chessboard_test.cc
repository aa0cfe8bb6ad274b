// groundcal calibrate in chessboard mode with the per-frame model on opencv-doc's left and right
// photographs, from the JPEG files: each frame's pose in calibrate's refined.json against
// cv::solvePnP on the same 54 corners (its dataset.json's rows): rotation median <= 0.05 deg,
// height median <= 0.05 %. The right camera's intrinsics come from cv::calibrateCamera on its
// photographs (opencv-doc ships none of its own that hold across the image), written as OpenCV's
// calibration file. Skipped, saying so, without opencv-doc. And Bouguet's hand-held photographs
// (../shared/realdata, skipped, saying so, where absent): calibrate's defaults give the per-frame
// answer of one board corner, the mount model is refused in words.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "groundcal/calibration_file.h"
#include "groundcal/circular.h"
#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/result.h"
#include "test_util.h"

namespace groundcal {
namespace {

namespace fs = std::filesystem;
const std::string kData = "/usr/share/doc/opencv-doc/examples/data/";

struct Agreement {
  std::size_t frames = 0;
  double median_rotation_deg = 0.0, max_rotation_deg = 0.0;
  double median_height = 0.0, max_height = 0.0;
};

// calibrate on the photographs `glob` with `camera`; every used frame against solvePnP.
Agreement CalibrateAndCompare(const std::string& glob, const std::string& camera,
                              const std::string& name) {
  const fs::path out =
      fs::temp_directory_path() / ("groundcal_calibrate_" + name + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string command =
      std::string("'") + GROUNDCAL_CLI + "' calibrate --images '" + glob + "' --camera '" + camera +
      "' --target '" + testing::SourcePath("tests/data/targets/opencv-left-chessboard.json") +
      "' --out '" + out.string() + "' --model per_frame --pictures-every 0 --quiet >/dev/null";
  const int code = std::system(command.c_str());
  EXPECT_TRUE(WIFEXITED(code) && WEXITSTATUS(code) <= 1) << command;
  const Dataset dataset = ReadDatasetFile((out / "dataset.json").string());
  const Result refined = ReadResultFile((out / "refined.json").string());
  fs::remove_all(out);
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = dataset.camera.K()(r, c);
  std::vector<double> rotation, height;
  for (const Frame& frame : dataset.frames) {
    if (frame.rejected) continue;
    const auto found = std::find_if(refined.frames.begin(), refined.frames.end(),
                                    [&](const FrameResult& f) { return f.id == frame.id; });
    if (found == refined.frames.end() || !found->ok) {
      ADD_FAILURE() << name << " " << frame.id << ": not refined";
      continue;
    }
    // The corners back from the rows: row r, corner c at board (c, r) * square.
    std::vector<cv::Point3d> board;
    std::vector<cv::Point2d> pixels;
    for (const LineObservation& line : frame.lines) {
      if (line.set != "rows") continue;
      for (std::size_t c = 0; c < line.points.size(); ++c) {
        board.emplace_back(c * 0.025, line.index * 0.025, 0.0);
        pixels.emplace_back(line.points[c].x(), line.points[c].y());
      }
    }
    EXPECT_EQ(board.size(), 54u) << frame.id;
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(board, pixels, K, dataset.camera.distortion, rvec, tvec, false,
                      cv::SOLVEPNP_ITERATIVE)) {
      ADD_FAILURE() << frame.id << ": solvePnP failed";
      continue;
    }
    OpenCvExtrinsics e;
    e.rvec = Eigen::Vector3d(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
    e.tvec = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    const GroundFromCamera pnp = FromBoardOnGround(e, Eigen::Vector2d::Zero());
    const GroundFromCamera ours = GroundFromCamera::FromPose(found->pose, dataset.camera_x);
    rotation.push_back(RotationDifferenceDeg(ours.rotation, pnp.rotation));
    height.push_back(std::abs(ours.translation.z() / pnp.translation.z() - 1.0));
  }
  Agreement a;
  a.frames = rotation.size();
  if (rotation.empty()) return a;
  std::sort(rotation.begin(), rotation.end());
  std::sort(height.begin(), height.end());
  a.median_rotation_deg = rotation[rotation.size() / 2];
  a.max_rotation_deg = rotation.back();
  a.median_height = height[height.size() / 2];
  a.max_height = height.back();
  std::printf(
      "%s: %zu photographs, rotation vs solvePnP median %.4f deg (max %.4f), height "
      "median %.4f %% (max %.4f %%)\n",
      name.c_str(), a.frames, a.median_rotation_deg, a.max_rotation_deg, 100 * a.median_height,
      100 * a.max_height);
  return a;
}

TEST(CalibrateChessboard, LeftPhotographsAgreeWithSolvePnP) {
  if (!fs::exists(kData + "left01.jpg") || !fs::exists(kData + "left_intrinsics.yml")) {
    GTEST_SKIP() << "opencv-doc's sample images are not installed (" << kData << ")";
  }
  const Agreement a =
      CalibrateAndCompare(kData + "left[0-9]*.jpg", kData + "left_intrinsics.yml", "left");
  EXPECT_GE(a.frames, 10u);
  EXPECT_LE(a.median_rotation_deg, 0.05);
  EXPECT_LE(a.median_height, 0.0005);
}

TEST(CalibrateChessboard, RightPhotographsAgreeWithSolvePnP) {
  if (!fs::exists(kData + "right01.jpg")) {
    GTEST_SKIP() << "opencv-doc's sample images are not installed (" << kData << ")";
  }
  // intrinsics.yml's M2 and D2 (the stereo calibration) fold back inside the image's corners
  // (k2 -0.11: the camera file check refuses them), so the right camera is calibrated here on
  // its own photographs, by cv::calibrateCamera (k1, k2, p1, p2).
  std::vector<std::vector<cv::Point3f>> boards;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<cv::Point3f> board;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 9; ++c) board.emplace_back(c * 0.025f, r * 0.025f, 0.0f);
  for (int k = 1; k <= 14; ++k) {
    char file[64];
    std::snprintf(file, sizeof file, "right%02d.jpg", k);
    if (!fs::exists(kData + file)) continue;  // right10.jpg is not among them
    const cv::Mat grey = cv::imread(kData + file, cv::IMREAD_GRAYSCALE);
    std::vector<cv::Point2f> found;
    if (grey.empty() || !cv::findChessboardCornersSB(grey, cv::Size(9, 6), found)) continue;
    boards.push_back(board);
    corners.push_back(found);
  }
  ASSERT_GE(corners.size(), 10u);
  cv::Mat m, d;
  std::vector<cv::Mat> rvecs, tvecs;
  const double rms = cv::calibrateCamera(boards, corners, cv::Size(640, 480), m, d, rvecs, tvecs,
                                         cv::CALIB_FIX_K3);
  std::printf("right camera: cv::calibrateCamera on %zu photographs, RMS %.3f px\n", corners.size(),
              rms);
  const fs::path camera =
      fs::temp_directory_path() / ("groundcal_right_camera_" + std::to_string(::getpid()) + ".yml");
  {
    // OpenCV's calibration file, as cv::calibrateCamera's samples write it.
    cv::FileStorage out(camera.string(), cv::FileStorage::WRITE);
    out << "image_width" << 640 << "image_height" << 480 << "camera_matrix" << m
        << "distortion_coefficients" << d;
  }
  const Agreement a = CalibrateAndCompare(kData + "right[0-9]*.jpg", camera.string(), "right");
  fs::remove(camera);
  EXPECT_GE(a.frames, 10u);
  EXPECT_LE(a.median_rotation_deg, 0.05);
  EXPECT_LE(a.median_height, 0.0005);
}

// Bouguet's Camera Calibration Toolbox example (../shared/realdata/bouguet-calib-example, whose
// licence keeps it out of the project): 20 photographs of a board held by hand. calibrate with
// its defaults chooses the per-frame model for a chessboard and says so; the board's origin is
// at one corner in every frame (the board's symmetry would let it jump to the opposite one, yaw
// by 180 deg); the per-frame median within 0.1 deg of solvePnP's (the same corners, the same
// labelling, the published intrinsics). With --model mount the check refuses the answer: exit 1
// with the sentence, on stderr and at the top of the report.
const fs::path kBouguet = testing::SourcePath("../shared/realdata/bouguet-calib-example");

struct CalibrateRun {
  int code = -1;
  std::string err;
};

CalibrateRun Calibrate(const std::string& flags, const fs::path& out) {
  const fs::path err = out.string() + ".err";
  const std::string command =
      std::string("'") + GROUNDCAL_CLI + "' calibrate --images '" + (kBouguet / "images").string() +
      "' --camera '" + testing::SourcePath("tests/data/cameras/bouguet-calib-example.yml") +
      "' --target '" + testing::SourcePath("tests/data/targets/bouguet-chessboard.json") +
      "' --out '" + out.string() + "' --pictures-every 0 --quiet " + flags + " >/dev/null 2>'" +
      err.string() + "'";
  const int code = std::system(command.c_str());
  CalibrateRun run;
  run.code = WIFEXITED(code) ? WEXITSTATUS(code) : -1;
  std::ifstream in(err);
  run.err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  fs::remove(err);
  return run;
}

std::string FileText(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(CalibrateBouguet, TheDefaultsGiveThePerFrameAnswerOfOneCorner) {
  if (!fs::exists(kBouguet / "images/Image1.tif")) {
    GTEST_SKIP() << "Bouguet's photographs are not here (" << kBouguet.string() << "): not tested";
  }
  const fs::path out =
      fs::temp_directory_path() / ("groundcal_bouguet_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const CalibrateRun run = Calibrate("", out);
  EXPECT_LE(run.code, 1) << run.err;
  EXPECT_NE(run.err.find("the per-frame model: the target is a chessboard"), std::string::npos)
      << run.err;
  const Dataset dataset = ReadDatasetFile((out / "dataset.json").string());
  const Result refined = ReadResultFile((out / "refined.json").string());
  cv::FileStorage yaml((out / "calibration.yaml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(yaml.isOpened());
  EXPECT_EQ(static_cast<std::string>(yaml["model"]), "per_frame");
  EXPECT_EQ(static_cast<int>(yaml["model_fits"]), 1);
  const double rms = static_cast<double>(yaml["rms_px"]);
  GroundPose median;
  median.yaw = static_cast<double>(yaml["pose"]["yaw"]);
  median.pitch = static_cast<double>(yaml["pose"]["pitch"]);
  median.roll = static_cast<double>(yaml["pose"]["roll"]);
  yaml.release();
  EXPECT_LT(rms, 0.5);

  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = dataset.camera.K()(r, c);
  std::vector<GroundPose> pnp_poses, ours;
  for (const Frame& frame : dataset.frames) {
    if (frame.rejected) continue;
    const auto found = std::find_if(refined.frames.begin(), refined.frames.end(),
                                    [&](const FrameResult& f) { return f.id == frame.id; });
    ASSERT_TRUE(found != refined.frames.end() && found->ok) << frame.id;
    std::vector<cv::Point3d> board;
    std::vector<cv::Point2d> pixels;
    for (const LineObservation& line : frame.lines) {
      if (line.set != "rows") continue;
      for (std::size_t c = 0; c < line.points.size(); ++c) {
        board.emplace_back(c * 0.03, line.index * 0.03, 0.0);
        pixels.emplace_back(line.points[c].x(), line.points[c].y());
      }
    }
    ASSERT_EQ(board.size(), 156u) << frame.id;
    cv::Mat rvec, tvec;
    ASSERT_TRUE(cv::solvePnP(board, pixels, K, dataset.camera.distortion, rvec, tvec, false,
                             cv::SOLVEPNP_ITERATIVE));
    OpenCvExtrinsics e;
    e.rvec = Eigen::Vector3d(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
    e.tvec = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    pnp_poses.push_back(FromBoardOnGround(e, Eigen::Vector2d::Zero()).ToPose());
    ours.push_back(found->pose);
  }
  fs::remove_all(out);
  EXPECT_GE(ours.size(), 19u);
  // One corner: every frame's yaw within a quarter turn of the frames' circular mean (with the
  // origin at either corner as the image happens to show it, 8 of the 19 frames were a half
  // turn off), and its lateral on the same side.
  std::vector<double> yaws;
  for (const GroundPose& p : ours) yaws.push_back(p.yaw);
  const double mean = CircularMeanDeg(yaws);
  int off = 0;
  for (const double yaw : yaws) off += std::abs(WrappedDeg(yaw - mean)) > 90.0 ? 1 : 0;
  EXPECT_EQ(off, 0) << "frames whose board origin is at another corner";
  // The median (angles on the circle) against solvePnP's.
  const GroundPose pnp = MedianPose(pnp_poses).first;
  std::printf(
      "Bouguet, calibrate's defaults: %zu frames, residual RMS %.3f px; median yaw %.3f, pitch "
      "%.3f, roll %.3f deg against solvePnP's %.3f, %.3f, %.3f\n",
      ours.size(), rms, median.yaw, median.pitch, median.roll, pnp.yaw, pnp.pitch, pnp.roll);
  EXPECT_LE(std::abs(WrappedDeg(median.yaw - pnp.yaw)), 0.1);
  EXPECT_LE(std::abs(median.pitch - pnp.pitch), 0.1);
  EXPECT_LE(std::abs(WrappedDeg(median.roll - pnp.roll)), 0.1);
}

TEST(CalibrateBouguet, TheMountModelIsRefusedInWords) {
  if (!fs::exists(kBouguet / "images/Image1.tif")) {
    GTEST_SKIP() << "Bouguet's photographs are not here (" << kBouguet.string() << "): not tested";
  }
  const fs::path out =
      fs::temp_directory_path() / ("groundcal_bouguet_mount_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const CalibrateRun run = Calibrate("--model mount", out);
  EXPECT_EQ(run.code, 1) << run.err;
  EXPECT_NE(run.err.find("not an answer: the frames do not share one mount: residual "),
            std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("for photographs taken by hand use --model per_frame"), std::string::npos)
      << run.err;
  const std::string report = FileText(out / "report.md");
  EXPECT_EQ(report.find("# Camera to ground\n\n**Not an answer: the frames do not share one mount"),
            0u)
      << report.substr(0, 300);
  cv::FileStorage yaml((out / "calibration.yaml").string(), cv::FileStorage::READ);
  EXPECT_EQ(static_cast<int>(yaml["model_fits"]), 0);
  const double rms = static_cast<double>(yaml["rms_px"]);
  const double per_frame = static_cast<double>(yaml["per_frame_rms_px"]);
  std::printf("Bouguet, --model mount: residual RMS %.2f px against %.3f px per frame\n", rms,
              per_frame);
  EXPECT_GT(rms, 3.0 * per_frame);
  yaml.release();
  fs::remove_all(out);
}

}  // namespace
}  // namespace groundcal
