// The conventions of geometry.md, pinned by the numbers of worked-example.md.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "groundcal/height_from_row.h"
#include "groundcal/projection.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::MatrixNear;
using testing::WorkedExampleK;
using testing::WorkedExamplePose;

TEST(WorkedExample, RotationMatrix) {
  Eigen::Matrix3d expected;
  expected << 0.0159366257, -0.1737674183, 0.984657762, -0.9998360705, 0.0056947432, 0.0171872652,
      -0.0085939598, -0.9847702546, -0.1736481777;
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose());
  EXPECT_TRUE(MatrixNear(g.rotation, expected, 1e-9));
  EXPECT_TRUE(MatrixNear(g.translation, Eigen::Vector3d(0, 0.3, 0.6), 0));
}

TEST(WorkedExample, AllZeroLooksStraightAhead) {
  const GroundFromCamera g = GroundFromCamera::FromPose(GroundPose{0, 0, 0, 1.0, 0.0, {}});
  // Camera z (optical axis) is ground X, camera x (right) is -Y, camera y (down) is -Z.
  EXPECT_TRUE(MatrixNear(g.rotation, CameraAxesInGround(), 0));
  EXPECT_TRUE(MatrixNear(g.rotation.col(2), Eigen::Vector3d::UnitX(), 0));
}

TEST(WorkedExample, SignsOfTheAngles) {
  // Pitch up lifts the optical axis; yaw left turns it towards +Y; roll clockwise seen from
  // behind tilts the camera's right axis (x) down.
  const auto axis = [](double yaw, double pitch, double roll) {
    return GroundFromCamera::FromPose(GroundPose{yaw, pitch, roll, 1, 0, {}}).rotation;
  };
  EXPECT_GT(axis(0, 10, 0).col(2).z(), 0.1);
  EXPECT_GT(axis(10, 0, 0).col(2).y(), 0.1);
  EXPECT_LT(axis(0, 0, 10).col(0).z(), -0.1);
}

TEST(WorkedExample, AnglesRoundTrip) {
  const GroundPose p = WorkedExamplePose();
  const GroundPose q = GroundFromCamera::FromPose(p).ToPose();
  EXPECT_NEAR(q.yaw, p.yaw, 1e-12);
  EXPECT_NEAR(q.pitch, p.pitch, 1e-12);
  EXPECT_NEAR(q.roll, p.roll, 1e-12);
}

TEST(WorkedExample, OpenCvExtrinsics) {
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose());
  const OpenCvExtrinsics e = ToOpenCv(g);
  EXPECT_TRUE(MatrixNear(e.rvec, Eigen::Vector3d(1.3388749712, -1.3272417686, 1.1038418508), 1e-9));
  EXPECT_TRUE(MatrixNear(e.tvec, Eigen::Vector3d(0.305107197, 0.5891537298, 0.099032727), 1e-9));
  const GroundFromCamera back = FromOpenCv(e);
  EXPECT_TRUE(MatrixNear(back.rotation, g.rotation, 1e-14));
  EXPECT_TRUE(MatrixNear(back.translation, g.translation, 1e-14));
}

TEST(WorkedExample, ProjectionMatchesOpenCv) {
  const Eigen::Matrix3d K = WorkedExampleK();
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose());
  struct Case {
    Eigen::Vector2d ground, pixel;
    double depth;
  };
  const Case cases[] = {
      {{5, 1.22}, {240.5271466575, 214.042109038}, 5.0432900007},
      {{10, 0}, {342.4166491753, 184.569533879}, 9.9456103473},
      {{20, -1.22}, {364.7593566038, 169.7611224005}, 19.771219504},
      {{3, 0.5}, {296.9530737262, 251.0842207603}, 3.0615996457},
  };
  const OpenCvExtrinsics e = ToOpenCv(g);
  for (const Case& c : cases) {
    double depth = 0;
    const auto pixel = ProjectGroundPoint(K, g, c.ground, &depth);
    ASSERT_TRUE(pixel.has_value());
    EXPECT_TRUE(MatrixNear(*pixel, c.pixel, 1e-9));
    EXPECT_NEAR(depth, c.depth, 1e-9);
    // OpenCV's projectPoints with the same rvec/tvec agrees.
    std::vector<cv::Point3d> object{{c.ground.x(), c.ground.y(), 0.0}};
    std::vector<cv::Point2d> image;
    cv::Matx33d k(480, 0, 320, 0, 480, 240, 0, 0, 1);
    cv::projectPoints(object, cv::Vec3d(e.rvec.x(), e.rvec.y(), e.rvec.z()),
                      cv::Vec3d(e.tvec.x(), e.tvec.y(), e.tvec.z()), k, cv::noArray(), image);
    EXPECT_NEAR(image[0].x, c.pixel.x(), 1e-9);
    EXPECT_NEAR(image[0].y, c.pixel.y(), 1e-9);
  }
}

TEST(WorkedExample, VanishingPointAndImageLines) {
  const Eigen::Matrix3d K = WorkedExampleK();
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose());
  const Eigen::Vector3d v = VanishingPoint(K, g, Eigen::Vector3d::UnitX());
  EXPECT_TRUE(MatrixNear(Eigen::Vector2d(v.x() / v.z(), v.y() / v.z()),
                         Eigen::Vector2d(327.7687706698, 155.2920293869), 1e-9));
  const Eigen::Vector3d expected[] = {{-0.3642796098, 0.9312896252, -25.2223759650},
                                      {-0.8943156543, 0.4474365994, 223.6454050493},
                                      {0.5585710533, 0.8294566766, -311.8901580809}};
  const double offsets[] = {-1.22, 0.0, 1.22};
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d line = ImageOfGroundLine(K, g, Eigen::Vector3d::UnitX(), offsets[k]);
    EXPECT_TRUE(MatrixNear(line, expected[k], 1e-9)) << "line " << k;
  }
}

TEST(WorkedExample, HeightFromRow) {
  const Eigen::Matrix3d K = WorkedExampleK();
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose());
  const Eigen::Vector3d l_left = ImageOfGroundLine(K, g, Eigen::Vector3d::UnitX(), 1.22);
  const Eigen::Vector3d l_mid = ImageOfGroundLine(K, g, Eigen::Vector3d::UnitX(), 0.0);
  const Eigen::Vector2d pa = RowCrossing(l_left, 400);
  const Eigen::Vector2d pb = RowCrossing(l_mid, 400);
  EXPECT_NEAR(pa.x(), -35.6132177775, 1e-9);
  EXPECT_NEAR(pb.x(), 450.1990353062, 1e-9);
  const HeightFromRowResult h =
      HeightFromRow(K, g.rotation, Eigen::Vector3d::UnitX(), pa, 1.22, pb, 0.0);
  EXPECT_NEAR(h.height, 0.6, 1e-12);
  EXPECT_NEAR(h.lateral, 0.3, 1e-12);
}

TEST(WorkedExample, BackProjection) {
  const Eigen::Matrix3d K = WorkedExampleK();
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose());
  const auto ground = BackProjectToGround(K, g, Eigen::Vector2d(300, 400));
  ASSERT_TRUE(ground.has_value());
  EXPECT_TRUE(MatrixNear(*ground, Eigen::Vector3d(1.1078581406, 0.3726696014, 0), 1e-9));
  // A pixel above the horizon does not reach the ground.
  EXPECT_FALSE(BackProjectToGround(K, g, Eigen::Vector2d(320, 100)).has_value());
}

TEST(BoardOnGround, RoundTripAndSolvePnp) {
  // A board at (2, 0.5) on the ground with x along X and y along -Y; its corners seen through the
  // worked-example pose give back that pose through cv::solvePnP and the helper.
  const Eigen::Matrix3d K = WorkedExampleK();
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose());
  const Eigen::Vector2d origin(2.0, 0.5);
  std::vector<cv::Point3d> board;
  std::vector<cv::Point2d> pixels;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 9; ++c) {
      board.emplace_back(c * 0.1, r * 0.1, 0.0);
      const Eigen::Vector2d ground = origin + Eigen::Vector2d(c * 0.1, -r * 0.1);
      const auto p = ProjectGroundPoint(K, g, ground);
      ASSERT_TRUE(p.has_value());
      pixels.emplace_back(p->x(), p->y());
    }
  }
  cv::Vec3d rvec, tvec;
  cv::Matx33d k(480, 0, 320, 0, 480, 240, 0, 0, 1);
  ASSERT_TRUE(
      cv::solvePnP(board, pixels, k, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_ITERATIVE));
  OpenCvExtrinsics e;
  e.rvec = Eigen::Vector3d(rvec[0], rvec[1], rvec[2]);
  e.tvec = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  const GroundFromCamera back = FromBoardOnGround(e, origin);
  EXPECT_LT(RotationDifferenceDeg(back.rotation, g.rotation), 1e-7);
  EXPECT_TRUE(MatrixNear(back.translation, g.translation, 1e-8));
  const OpenCvExtrinsics again = ToBoardOnGround(g, origin);
  EXPECT_TRUE(MatrixNear(again.tvec, e.tvec, 1e-8));
  EXPECT_TRUE(MatrixNear(FromBoardOnGround(again, origin).translation, g.translation, 1e-12));
}

TEST(Camera, DistortionRoundTrip) {
  CameraIntrinsics camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = 535.9;
  camera.fy = 535.9;
  camera.cx = 342.3;
  camera.cy = 235.6;
  camera.distortion = {-0.266, -0.0386, 0.00178, -0.00028, 0.238};
  std::vector<Eigen::Vector2d> ideal;
  for (double i = 0; i < 640; i += 80) {
    for (double j = 0; j < 480; j += 60) ideal.emplace_back(i, j);
  }
  const auto raw = DistortPixels(camera, ideal);
  const auto back = UndistortPixels(camera, raw);
  for (size_t k = 0; k < ideal.size(); ++k) {
    EXPECT_TRUE(MatrixNear(back[k], ideal[k], 1e-6)) << "pixel " << k;
  }
}

// A strong barrel lens whose polynomial folds over inside the image (r_d = r_u (1 - 0.5 r_u^2)
// peaks at r_d = 0.544, the image corner is at 1.05): Newton must not return the second root
// that the fold creates on the far side of the principal point, where the radial factor is
// negative. Inside the fold every pixel round-trips; beyond it (no valid inverse) the pixel is
// handed to OpenCV, whose answer at least stays on the pixel's side.
TEST(Camera, FoldedLensGivesNoSpuriousRoot) {
  CameraIntrinsics camera;
  camera.width = 1280;
  camera.height = 720;
  camera.fx = camera.fy = 700.0;
  camera.cx = 640.0;
  camera.cy = 360.0;
  camera.distortion = {-0.5, 0.0, 0.0, 0.0, 0.0};
  std::vector<Eigen::Vector2d> raw;
  for (double i = 0; i <= 1280; i += 16) {
    for (double j = 0; j <= 720; j += 16) raw.emplace_back(i, j);
  }
  const auto ideal = UndistortPixels(camera, raw);
  const Eigen::Vector2d c(camera.cx, camera.cy);
  int inside = 0, beyond = 0;
  for (size_t k = 0; k < raw.size(); ++k) {
    const double r = (raw[k] - c).norm() / camera.fx;
    if ((raw[k] - c).norm() < 1e-9) continue;
    EXPECT_GT((ideal[k] - c).dot(raw[k] - c), 0.0)
        << "raw " << raw[k].transpose() << " -> " << ideal[k].transpose();
    if (r < 0.5) {
      ++inside;
      EXPECT_TRUE(MatrixNear(DistortPixel(camera, ideal[k]), raw[k], 1e-9)) << "pixel " << k;
    } else {
      ++beyond;
    }
  }
  EXPECT_GT(inside, 100);
  EXPECT_GT(beyond, 100);
}

TEST(Camera, ReadsOpenCvCalibrationFile) {
  const std::string path = "/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml";
  const CameraIntrinsics camera = ReadOpenCvIntrinsics(path);
  EXPECT_EQ(camera.width, 640);
  EXPECT_EQ(camera.height, 480);
  EXPECT_NEAR(camera.fx, 535.91573396163199, 1e-12);
  EXPECT_NEAR(camera.cx, 342.28315473308373, 1e-12);
  ASSERT_EQ(camera.distortion.size(), 5u);
  EXPECT_NEAR(camera.distortion[0], -0.26637260909660682, 1e-15);
  EXPECT_THROW(ReadOpenCvIntrinsics("/nonexistent/file.yml"), InputError);
}

TEST(Camera, CheckRefusesBadIntrinsics) {
  CameraIntrinsics camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 500;
  camera.Check();
  camera.distortion = {0.1, 0.2, 0.3};
  EXPECT_THROW(camera.Check(), InputError);
  camera.distortion.clear();
  camera.fx = -1;
  EXPECT_THROW(camera.Check(), InputError);
}

}  // namespace
}  // namespace groundcal
