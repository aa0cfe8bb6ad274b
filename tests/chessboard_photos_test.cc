// The closed form on real photographs: opencv-doc's chessboard views (left01.jpg ... left14.jpg,
// no left10) with their calibration (left_intrinsics.yml). The board lies on "the ground" (board
// x along X, board y along -Y, geometry.md), so each row of 9 inner corners is a ground line
// parallel to X at Y = -r * square. The closed form on a few rows, and the per-frame refinement
// of all six rows, are compared with cv::solvePnP on all 54 corners, converted with
// FromBoardOnGround.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/projection.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "test_util.h"

namespace groundcal {
namespace {

const std::string kDataDir = "/usr/share/doc/opencv-doc/examples/data/";
const std::vector<std::string> kImages = {"left01", "left02", "left03", "left04", "left05",
                                          "left06", "left07", "left08", "left09", "left11",
                                          "left12", "left13", "left14"};
constexpr int kCols = 9;  // inner corners per row
constexpr int kRows = 6;  // rows of inner corners

// Requirements of the issue.
constexpr double kMaxMedianRotationDeg = 0.6;
constexpr double kMaxRotationDeg = 1.5;
constexpr double kMaxMedianHeightRel = 0.006;
constexpr double kMaxHeightRel = 0.025;
// The same for the refinement (per_frame model, all six rows).
constexpr double kRefinedMaxMedianRotationDeg = 0.6;
constexpr double kRefinedMaxRotationDeg = 1.2;
constexpr double kRefinedMaxMedianHeightRel = 0.005;
constexpr double kRefinedMaxHeightRel = 0.02;

struct Measurement {
  std::string image;
  double rotation_deg = 0.0;  // closed form vs solvePnP
  double height_rel = 0.0;    // |h_cf - h_pnp| / h_pnp
  double height_cf = 0.0;     // m
  double height_pnp = 0.0;    // m
  double rms_px = 0.0;        // closed form's fit of the rows it used
};

// The refined inner corners of one image (row-major, kCols per row), or nullopt when the board
// is not found.
std::optional<std::vector<cv::Point2f>> DetectCorners(const std::string& path) {
  const cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) return std::nullopt;
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(gray, cv::Size(kCols, kRows), corners)) return std::nullopt;
  // As OpenCV's calibration sample (which wrote left_intrinsics.yml) refines them.
  cv::cornerSubPix(gray, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.0001));
  return corners;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Max(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

// Closed form on the given corner rows vs solvePnP on all corners, for every image. Detection
// failures are reported (naming the image) and the image is left out.
std::vector<Measurement> MeasureAll(const std::vector<int>& rows) {
  const CameraIntrinsics camera = ReadOpenCvIntrinsics(kDataDir + "left_intrinsics.yml");
  const double square = 0.025;  // m, the yml's square_size
  const cv::Matx33d cv_k(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
  const cv::Mat cv_dist(camera.distortion, /*copyData=*/true);

  // Board coordinates of the corners, in findChessboardCorners' order.
  std::vector<cv::Point3d> board;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) board.emplace_back(c * square, r * square, 0.0);
  }

  std::vector<Measurement> out;
  for (const std::string& name : kImages) {
    const auto corners = DetectCorners(kDataDir + name + ".jpg");
    if (!corners) {
      ADD_FAILURE() << name << ".jpg: chessboard (9x6 inner corners) not detected";
      continue;
    }
    std::vector<Eigen::Vector2d> raw;
    std::vector<cv::Point2d> raw_cv;
    for (const auto& p : *corners) {
      raw.emplace_back(p.x, p.y);
      raw_cv.emplace_back(p.x, p.y);
    }
    const std::vector<Eigen::Vector2d> ideal = UndistortPixels(camera, raw);

    // The closed form: row r is the ground line Y = -r * square, parallel to X.
    LineSetView view;
    view.name = name;
    view.direction_deg = 0.0;
    for (int r : rows) {
      view.offsets.push_back(-r * square);
      view.points.emplace_back(ideal.begin() + r * kCols, ideal.begin() + (r + 1) * kCols);
    }
    ClosedFormSolution cf;
    try {
      cf = SolveLineSet(camera.K(), view, /*camera_x=*/0.0, std::nullopt);
    } catch (const std::exception& e) {
      ADD_FAILURE() << name << ".jpg: closed form failed: " << e.what();
      continue;
    }

    // The reference: solvePnP on all 54 raw corners with the lens distortion.
    cv::Vec3d rvec, tvec;
    if (!cv::solvePnP(board, raw_cv, cv_k, cv_dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) {
      ADD_FAILURE() << name << ".jpg: solvePnP failed";
      continue;
    }
    OpenCvExtrinsics camera_from_board;
    camera_from_board.rvec = Eigen::Vector3d(rvec[0], rvec[1], rvec[2]);
    camera_from_board.tvec = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
    const GroundFromCamera pnp = FromBoardOnGround(camera_from_board, Eigen::Vector2d(0.0, 0.0));

    Measurement m;
    m.image = name;
    m.rotation_deg = RotationDifferenceDeg(cf.pose.rotation, pnp.rotation);
    m.height_cf = cf.pose.translation.z();
    m.height_pnp = pnp.translation.z();
    m.height_rel = std::abs(m.height_cf - m.height_pnp) / m.height_pnp;
    m.rms_px = cf.rms_px;
    out.push_back(m);
  }
  return out;
}

void ReportAndCheck(const std::string& title, const std::vector<Measurement>& measurements) {
  ASSERT_FALSE(measurements.empty());
  std::printf("%s\n", title.c_str());
  std::printf("%-8s %12s %12s %10s %10s %8s\n", "image", "rot diff deg", "height diff", "h_cf m",
              "h_pnp m", "rms px");
  std::vector<double> rotation, height;
  for (const Measurement& m : measurements) {
    std::printf("%-8s %12.3f %11.2f%% %10.4f %10.4f %8.3f\n", m.image.c_str(), m.rotation_deg,
                100.0 * m.height_rel, m.height_cf, m.height_pnp, m.rms_px);
    rotation.push_back(m.rotation_deg);
    height.push_back(m.height_rel);
  }
  std::printf("median   %12.3f %11.2f%%\nmax      %12.3f %11.2f%%\n\n", Median(rotation),
              100.0 * Median(height), Max(rotation), 100.0 * Max(height));
  std::fflush(stdout);
  EXPECT_LE(Median(rotation), kMaxMedianRotationDeg);
  EXPECT_LE(Max(rotation), kMaxRotationDeg);
  EXPECT_LE(Median(height), kMaxMedianHeightRel);
  EXPECT_LE(Max(height), kMaxHeightRel);
}

TEST(ChessboardPhotos, ThreeRowsMatchSolvePnP) {
  const std::vector<Measurement> m = MeasureAll({0, 2, 5});
  EXPECT_EQ(m.size(), kImages.size());
  ReportAndCheck("closed form on rows 0, 2, 5 vs solvePnP on all 54 corners", m);
}

TEST(ChessboardPhotos, AllSixRowsMatchSolvePnP) {
  const std::vector<Measurement> m = MeasureAll({0, 1, 2, 3, 4, 5});
  EXPECT_EQ(m.size(), kImages.size());
  ReportAndCheck("closed form on all six rows vs solvePnP on all 54 corners", m);
}

TEST(ChessboardPhotos, CornersReprojectedFromSolvePnPGiveItsPoseExactly) {
  // The conventions on the photographs' own poses: corners projected without noise from
  // solvePnP's pose give that pose back to rounding, so the differences above are the
  // measurement's, not a sign or twin-solution error.
  const CameraIntrinsics camera = ReadOpenCvIntrinsics(kDataDir + "left_intrinsics.yml");
  const double square = 0.025;
  const cv::Matx33d cv_k(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
  const cv::Mat cv_dist(camera.distortion, /*copyData=*/true);
  std::vector<cv::Point3d> board;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) board.emplace_back(c * square, r * square, 0.0);
  }
  for (const std::string& name : kImages) {
    const auto corners = DetectCorners(kDataDir + name + ".jpg");
    ASSERT_TRUE(corners.has_value()) << name << ".jpg: chessboard not detected";
    const std::vector<cv::Point2d> raw(corners->begin(), corners->end());
    cv::Vec3d rvec, tvec;
    ASSERT_TRUE(cv::solvePnP(board, raw, cv_k, cv_dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE));
    OpenCvExtrinsics camera_from_board;
    camera_from_board.rvec = Eigen::Vector3d(rvec[0], rvec[1], rvec[2]);
    camera_from_board.tvec = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
    const GroundFromCamera pnp = FromBoardOnGround(camera_from_board, Eigen::Vector2d(0.0, 0.0));
    // Ideal pixels of the corners seen from solvePnP's pose (no distortion, no noise).
    std::vector<cv::Point2d> projected;
    cv::projectPoints(board, rvec, tvec, cv_k, cv::noArray(), projected);
    LineSetView view;
    view.name = name;
    for (int r : {0, 2, 5}) {
      view.offsets.push_back(-r * square);
      std::vector<Eigen::Vector2d> points;
      for (int c = 0; c < kCols; ++c) {
        points.emplace_back(projected[r * kCols + c].x, projected[r * kCols + c].y);
      }
      view.points.push_back(points);
    }
    const ClosedFormSolution cf = SolveLineSet(camera.K(), view, 0.0, std::nullopt);
    EXPECT_LT(RotationDifferenceDeg(cf.pose.rotation, pnp.rotation), 1e-9) << name;
    EXPECT_NEAR(cf.pose.translation.z(), pnp.translation.z(), 1e-12) << name;
    // The lateral position (Y of the optical centre) is observed by the rows too.
    EXPECT_NEAR(cf.pose.translation.y(), pnp.translation.y(), 1e-12) << name;
  }
}

// solvePnP (iterative, with the lens distortion) on all 54 raw corners, as a ground pose.
std::optional<GroundFromCamera> SolvePnPOnGround(const CameraIntrinsics& camera, double square,
                                                 const std::vector<cv::Point2f>& corners) {
  std::vector<cv::Point3d> board;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) board.emplace_back(c * square, r * square, 0.0);
  }
  const cv::Matx33d cv_k(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
  const cv::Mat cv_dist(camera.distortion, /*copyData=*/true);
  const std::vector<cv::Point2d> raw(corners.begin(), corners.end());
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(board, raw, cv_k, cv_dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) {
    return std::nullopt;
  }
  OpenCvExtrinsics camera_from_board;
  camera_from_board.rvec = Eigen::Vector3d(rvec[0], rvec[1], rvec[2]);
  camera_from_board.tvec = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  return FromBoardOnGround(camera_from_board, Eigen::Vector2d(0.0, 0.0));
}

TEST(ChessboardPhotos, RefinedPerFrameOnAllSixRowsMatchesSolvePnP) {
  // One dataset with one frame per photograph: the six rows are the lines of one set (direction
  // 0, offsets 0, -0.025, ..., -0.125 m), observed as the raw (distorted) corner pixels; the
  // library undistorts them, seeds every frame from the closed form and refines them together
  // with the per_frame model and default options.
  const CameraIntrinsics camera = ReadOpenCvIntrinsics(kDataDir + "left_intrinsics.yml");
  const double square = 0.025;  // m, the yml's square_size
  Dataset dataset;
  dataset.camera = camera;
  dataset.camera_x = 0.0;
  LineSet rows;
  rows.name = "rows";
  rows.direction_deg = 0.0;
  for (int r = 0; r < kRows; ++r) rows.offsets.push_back(-r * square);
  dataset.line_sets.push_back(rows);
  std::vector<GroundFromCamera> pnp;
  for (const std::string& name : kImages) {
    const auto corners = DetectCorners(kDataDir + name + ".jpg");
    ASSERT_TRUE(corners.has_value()) << name << ".jpg: chessboard (9x6 inner corners) not detected";
    const auto reference = SolvePnPOnGround(camera, square, *corners);
    ASSERT_TRUE(reference.has_value()) << name << ".jpg: solvePnP failed";
    pnp.push_back(*reference);
    Frame frame;
    frame.id = name;
    for (int r = 0; r < kRows; ++r) {
      LineObservation line;
      line.set = rows.name;
      line.index = r;
      for (int c = 0; c < kCols; ++c) {
        const cv::Point2f& p = (*corners)[r * kCols + c];
        line.points.emplace_back(p.x, p.y);
      }
      frame.lines.push_back(line);
    }
    dataset.frames.push_back(frame);
  }

  const Result result = Refine(dataset, RefineOptions{}, "opencv-doc left*.jpg");
  ASSERT_EQ(result.frames.size(), kImages.size());
  EXPECT_EQ(result.summary.ok, static_cast<int>(kImages.size()));

  std::printf(
      "per_frame refinement of all six rows (one dataset, %zu frames) vs solvePnP on all 54 "
      "corners\n",
      kImages.size());
  std::printf("%-8s %9s %9s %9s %9s %9s %9s %9s %9s %7s %7s\n", "image", "rot cf", "rot ref",
              "h cf", "h ref", "sd h ref", "h_cf m", "h_ref m", "h_pnp m", "rms cf", "rms ref");
  std::vector<double> rotation_cf, rotation, height_cf, height;
  for (size_t i = 0; i < result.frames.size(); ++i) {
    const FrameResult& f = result.frames[i];
    if (!f.ok || !f.pose_closed_form) {
      ADD_FAILURE() << kImages[i] << ".jpg: not refined: " << f.error;
      continue;
    }
    const GroundFromCamera refined = GroundFromCamera::FromPose(f.pose);
    const GroundFromCamera cf = GroundFromCamera::FromPose(*f.pose_closed_form);
    const double h_pnp = pnp[i].translation.z();
    rotation_cf.push_back(RotationDifferenceDeg(cf.rotation, pnp[i].rotation));
    rotation.push_back(RotationDifferenceDeg(refined.rotation, pnp[i].rotation));
    height_cf.push_back(std::abs(f.pose_closed_form->height - h_pnp) / h_pnp);
    height.push_back(std::abs(f.pose.height - h_pnp) / h_pnp);
    // The closed form's RMS over the same (undistorted) points, for comparison.
    const std::vector<LineSetView> views = FrameLineSetViews(dataset, dataset.frames[i]);
    double sum = 0.0;
    int count = 0;
    for (size_t k = 0; k < views[0].points.size(); ++k) {
      const Eigen::Vector3d line =
          ImageOfGroundLine(camera.K(), cf, Eigen::Vector3d::UnitX(), views[0].offsets[k]);
      for (const Eigen::Vector2d& p : views[0].points[k]) {
        const double d = SignedDistanceToLine(line, p);
        sum += d * d;
        ++count;
      }
    }
    // The refinement's own 1 sigma of the height, relative, for scale.
    const double sd_h = f.sigma ? f.sigma->height / f.pose.height : 0.0;
    std::printf("%-8s %9.3f %9.3f %8.2f%% %8.2f%% %8.2f%% %9.4f %9.4f %9.4f %7.3f %7.3f\n",
                kImages[i].c_str(), rotation_cf.back(), rotation.back(), 100.0 * height_cf.back(),
                100.0 * height.back(), 100.0 * sd_h, f.pose_closed_form->height, f.pose.height,
                h_pnp, std::sqrt(sum / count), f.rms_px.value_or(0.0));
  }
  ASSERT_FALSE(rotation.empty());
  std::printf("median   %9.3f %9.3f %8.2f%% %8.2f%%\nmax      %9.3f %9.3f %8.2f%% %8.2f%%\n",
              Median(rotation_cf), Median(rotation), 100.0 * Median(height_cf),
              100.0 * Median(height), Max(rotation_cf), Max(rotation), 100.0 * Max(height_cf),
              100.0 * Max(height));
  std::printf(
      "(rot: angle between rotations, deg; h: |h - h_pnp| / h_pnp; sd h: the refinement's 1 "
      "sigma / h; rms: px)\n\n");
  std::fflush(stdout);
  EXPECT_LE(Median(rotation), kRefinedMaxMedianRotationDeg);
  EXPECT_LE(Max(rotation), kRefinedMaxRotationDeg);
  EXPECT_LE(Median(height), kRefinedMaxMedianHeightRel);
  EXPECT_LE(Max(height), kRefinedMaxHeightRel);
}

}  // namespace
}  // namespace groundcal
