// groundcal export (export.h, export_file.h): the conversions (URDF's fixed-axis rpy against
// groundcal's angles, the quaternion, the 4x4 matrix and its inverse), checked by rotating
// points both ways; the pose a result gives (mount, a frame, the errors); and each format read
// back by the tool that owns it: OpenCV's cv::FileStorage (and cv::projectPoints), nlohmann for
// JSON, PyYAML for the ROS transform and camera_info, Python's xml.etree for URDF (Debian's
// /usr/bin/python3). In each, a ground point mapped into the camera through the transform read
// back lands on the pixel of groundcal's own projection (ProjectGroundPoint) within 1e-9 px, and
// a camera point mapped to the ground lands where GroundFromCamera puts it.
#include "groundcal/export.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "groundcal/export_file.h"
#include "groundcal/projection.h"
#include "groundcal/result.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::MatrixNear;

// The pixel tolerance of every round trip (the issue's figure).
constexpr double kPixelTolerance = 1e-9;

// Rz(yaw) Ry(pitch) Rx(roll) from Eigen's angle-axis: URDF's convention written independently
// of the library's VehicleRotation.
Eigen::Matrix3d FixedAxisXyz(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A camera with every number different (non-square pixels, off-centre principal point).
CameraIntrinsics TestCamera() {
  CameraIntrinsics c;
  c.width = 1280;
  c.height = 720;
  c.fx = 812.5;
  c.fy = 798.25;
  c.cx = 655.3;
  c.cy = 371.9;
  return c;
}

// A result with a mount (all five numbers non-zero, no x: X from the dataset's camera_x) and
// sigma, a solved frame with its own pose and x, and a failed frame.
Result TestResult() {
  Result r;
  r.method = "refined";
  r.mount = GroundPose{2.5, -7.25, 1.75, 1.42, -0.37, std::nullopt};
  constexpr double kNotObserved = std::numeric_limits<double>::quiet_NaN();
  r.mount_sigma = GroundPose{kNotObserved, 0.031, 0.045, 0.0021, kNotObserved, std::nullopt};
  r.mount_unobservable = {"yaw", "lateral"};
  FrameResult ok;
  ok.id = "000007";
  ok.ok = true;
  ok.pose = GroundPose{-3.1, -11.5, -2.2, 0.95, 0.41, 1.6};
  ok.sigma = GroundPose{0.02, 0.03, 0.04, 0.005, 0.006, 0.01};
  FrameResult failed;
  failed.id = "000008";
  failed.error = "lines are parallel in the image: vanishing point at infinity";
  r.frames = {ok, failed};
  r.UpdateCounts();
  return r;
}

constexpr double kCameraX = 2.1;  // the dataset's camera_position.x for the mount

RobotFrames TestFrames() {
  RobotFrames f;
  f.camera = "front_camera_optical_frame";
  f.base_link_in_ground = Eigen::Vector3d(-1.05, 0.12, 0.34);
  return f;
}

// Ground points in view of both test poses, and camera points to send the other way.
const std::vector<Eigen::Vector2d>& GroundPoints() {
  static const std::vector<Eigen::Vector2d> points = {
      {6.0, 1.5}, {12.0, -2.0}, {25.0, 0.3}, {4.0, -1.0}};
  return points;
}
const std::vector<Eigen::Vector3d>& CameraPoints() {
  static const std::vector<Eigen::Vector3d> points = {{0.3, -0.2, 5.0}, {-1.0, 0.5, 12.0}};
  return points;
}

Eigen::Vector2d Pixel(const GroundFromCamera& g, const Eigen::Vector2d& ground) {
  const std::optional<Eigen::Vector2d> pixel = ProjectGroundPoint(TestCamera().K(), g, ground);
  EXPECT_TRUE(pixel.has_value()) << ground.transpose();
  return pixel.value_or(Eigen::Vector2d::Zero());
}

// ---- the conversions ---------------------------------------------------------------------------

TEST(UrdfRpy, ComposesBackToTheRotationFixedAxesXThenYThenZ) {
  std::mt19937_64 rng(13);
  std::vector<GroundPose> poses = {TestResult().mount.value(), TestResult().frames[0].pose};
  for (int k = 0; k < 200; ++k) poses.push_back(testing::RandomPose(rng));
  for (const GroundPose& pose : poses) {
    const Eigen::Matrix3d r = GroundFromCamera::FromPose(pose).rotation;
    const Eigen::Vector3d rpy = UrdfRpy(r);
    EXPECT_TRUE(MatrixNear(FixedAxisXyz(rpy[0], rpy[1], rpy[2]), r, 1e-14));
    EXPECT_TRUE(MatrixNear(UrdfRotation(rpy), r, 1e-14));
    EXPECT_LE(std::abs(rpy[1]), kPi / 2.0);
    // Points rotated both ways: camera to ground with the rpy, and back with its transpose.
    for (const Eigen::Vector3d& p : CameraPoints()) {
      EXPECT_TRUE(MatrixNear(UrdfRotation(rpy) * p, r * p, 1e-13));
      EXPECT_TRUE(MatrixNear(UrdfRotation(rpy).transpose() * (r * p), p, 1e-13));
    }
  }
}

TEST(UrdfRpy, ALevelForwardCameraIsMinus90Then0ThenMinus90) {
  // The optical frame of a camera looking along base_link's x, the familiar ROS optical rpy.
  const Eigen::Vector3d rpy = UrdfRpy(GroundFromCamera::FromPose(GroundPose{}).rotation);
  EXPECT_TRUE(MatrixNear(rpy, Eigen::Vector3d(-kPi / 2.0, 0.0, -kPi / 2.0), 1e-15));
  // And it is not groundcal's angles: URDF's pitch turns the other way about y.
  const Eigen::Vector3d up = UrdfRpy(VehicleRotation(0.0, 0.2, 0.0));
  EXPECT_NEAR(up[1], -0.2, 1e-15);
  EXPECT_TRUE(
      MatrixNear(UrdfRotation(Eigen::Vector3d(0.1, 0.2, 0.3)), FixedAxisXyz(0.1, 0.2, 0.3), 1e-15));
}

TEST(UrdfRpy, GimbalLockGivesTheRotationBack) {
  for (const double pitch : {kPi / 2.0, -kPi / 2.0}) {
    const Eigen::Matrix3d r = FixedAxisXyz(0.4, pitch, -1.1);
    const Eigen::Vector3d rpy = UrdfRpy(r);
    EXPECT_EQ(rpy[0], 0.0);
    EXPECT_NEAR(rpy[1], pitch, 1e-15);
    EXPECT_TRUE(MatrixNear(UrdfRotation(rpy), r, 1e-14));
  }
}

TEST(RotationQuaternion, TheSameRotationWithWPositive) {
  std::mt19937_64 rng(5);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Matrix3d r = GroundFromCamera::FromPose(testing::RandomPose(rng)).rotation;
    const Eigen::Quaterniond q = RotationQuaternion(r);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    for (const Eigen::Vector3d& p : CameraPoints()) {
      EXPECT_TRUE(MatrixNear(q * p, r * p, 1e-13));
      EXPECT_TRUE(MatrixNear(q.conjugate() * (r * p), p, 1e-13));
    }
  }
}

TEST(GroundFromCameraMatrix, ItsInverseIsOpenCvsExtrinsics) {
  const GroundFromCamera g = GroundFromCamera::FromPose(testing::WorkedExamplePose());
  const Eigen::Matrix4d m = GroundFromCameraMatrix(g);
  const Eigen::Matrix4d inverse = CameraFromGroundMatrix(g);
  EXPECT_TRUE(MatrixNear(m * inverse, Eigen::Matrix4d::Identity(), 1e-15));
  EXPECT_TRUE(MatrixNear(inverse * m, Eigen::Matrix4d::Identity(), 1e-15));
  EXPECT_TRUE(MatrixNear(inverse, m.inverse(), 1e-14));
  EXPECT_TRUE(MatrixNear(m.row(3), Eigen::RowVector4d(0, 0, 0, 1), 0.0));
  // worked-example.md's OpenCV tvec is camera_from_ground's translation.
  EXPECT_TRUE(MatrixNear(inverse.topRightCorner<3, 1>(),
                         Eigen::Vector3d(0.305107197, 0.5891537298, 0.099032727), 1e-9));
  // A ground point through the inverse lands on worked-example.md's pixel.
  const Eigen::Vector4d p = inverse * Eigen::Vector4d(5.0, 1.22, 0.0, 1.0);
  const Eigen::Vector3d pixel = testing::WorkedExampleK() * p.head<3>();
  EXPECT_NEAR(pixel.x() / pixel.z(), 240.5271466575, 1e-9);
  EXPECT_NEAR(pixel.y() / pixel.z(), 214.042109038, 1e-9);
}

// ---- the pose of a result ----------------------------------------------------------------------

TEST(SelectPose, TheMountOrOneFrame) {
  const Result r = TestResult();
  const ExportedPose mount = SelectPose(r, "", kCameraX, "r.json");
  EXPECT_EQ(mount.of, "mount");
  EXPECT_EQ(mount.result, "r.json");
  EXPECT_EQ(mount.unobservable, r.mount_unobservable);
  ASSERT_TRUE(mount.sigma.has_value());
  EXPECT_EQ(mount.sigma->roll, 0.045);
  EXPECT_TRUE(MatrixNear(mount.ground_from_camera.translation,
                         Eigen::Vector3d(kCameraX, -0.37, 1.42), 0.0));
  const ExportedPose frame = SelectPose(r, "000007", kCameraX, "r.json");
  EXPECT_EQ(frame.of, "frame 000007");
  EXPECT_TRUE(frame.unobservable.empty());
  // The frame's own x, not the dataset's.
  EXPECT_TRUE(
      MatrixNear(frame.ground_from_camera.translation, Eigen::Vector3d(1.6, 0.41, 0.95), 0.0));
  EXPECT_TRUE(MatrixNear(frame.ground_from_camera.rotation,
                         GroundFromCamera::FromPose(r.frames[0].pose).rotation, 0.0));
}

std::string SelectError(const Result& r, const std::string& frame) {
  try {
    SelectPose(r, frame, 0.0, "r.json");
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for frame '" << frame << "'";
  return "";
}

TEST(SelectPose, SaysWhatIsMissing) {
  Result r = TestResult();
  EXPECT_EQ(SelectError(r, "000099"),
            "r.json: no frame \"000099\" in the result (its frames: \"000007\", \"000008\")");
  EXPECT_EQ(SelectError(r, "000008"),
            "r.json: frame \"000008\" was not solved: lines are parallel in the image: "
            "vanishing point at infinity");
  r.mount.reset();
  r.mount_sigma.reset();
  EXPECT_EQ(SelectError(r, ""),
            "r.json: the result has no mount (method \"refined\"): give --frame ID to export one "
            "frame's pose (solved frames: \"000007\")");
}

// A pose with numbers held at their seed is not exported as if measured (issue #26): the error
// names them and how to observe them.
TEST(CheckObservedForExport, NamesTheHeldNumbersAndTheWaysToObserveThem) {
  const Result r = TestResult();
  const ExportedPose mount = SelectPose(r, "", kCameraX, "r.json");
  try {
    CheckObservedForExport(mount, "--allow-unobserved");
    ADD_FAILURE() << "a held yaw and lateral passed";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("r.json: the mount's yaw and lateral are not observed (held at their "
                            "seed",
                            0),
              0u)
        << message;
    for (const char* part :
         {"--heading-sigma", "--lateral-sigma", "--model per_frame", "give --allow-unobserved"}) {
      EXPECT_NE(message.find(part), std::string::npos) << part << " in " << message;
    }
  }
  Result yaw_only = r;
  yaw_only.mount_unobservable = {"yaw"};
  yaw_only.mount_sigma->lateral = 0.01;
  try {
    CheckObservedForExport(SelectPose(yaw_only, "", kCameraX, "r.json"), "allow_unobserved=True");
    ADD_FAILURE() << "a held yaw passed";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("the mount's yaw is not observed (held at its seed"), std::string::npos)
        << message;
    EXPECT_EQ(message.find("--lateral-sigma"), std::string::npos) << message;
    EXPECT_NE(message.find("give allow_unobserved=True"), std::string::npos) << message;
  }
  // A frame's pose, and a mount with everything observed, pass.
  EXPECT_NO_THROW(CheckObservedForExport(SelectPose(r, "000007", kCameraX, "r.json"), "-"));
  Result observed = r;
  observed.mount_unobservable.clear();
  observed.mount_sigma = GroundPose{0.1, 0.031, 0.045, 0.0021, 0.01, std::nullopt};
  EXPECT_NO_THROW(CheckObservedForExport(SelectPose(observed, "", kCameraX, "r.json"), "-"));
}

TEST(RobotFrames, RefusesNamesAndOffsetsThatCannotBeWritten) {
  RobotFrames f = TestFrames();
  EXPECT_NO_THROW(f.Check());
  for (const std::string bad : {"", "-cam", "/cam", "my camera", "cam\"", "cam<", "base_link"}) {
    f.camera = bad;
    EXPECT_THROW(f.Check(), InputError) << bad;
  }
  f = TestFrames();
  f.base_link_in_ground.y() = std::nan("");
  EXPECT_THROW(f.Check(), InputError);
  f.base_link_in_ground.y() = 2e6;
  EXPECT_THROW(f.Check(), InputError);
}

TEST(ExportFormat, NamesAndUnknownOnes) {
  for (const ExportFormat f : {ExportFormat::kRos, ExportFormat::kUrdf, ExportFormat::kOpenCv,
                               ExportFormat::kJson, ExportFormat::kCameraInfo}) {
    EXPECT_EQ(ParseExportFormat(ExportFormatName(f)), f);
  }
  try {
    ParseExportFormat("sdf");
    ADD_FAILURE() << "sdf parsed";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "format: 'sdf' is not one of ros, urdf, opencv, json, camera_info");
  }
}

// ---- the formats, read back ---------------------------------------------------------------------

// The two poses every format is tested on: the mount (X from camera_x) and a frame (its own x).
std::vector<ExportedPose> TestPoses() {
  return {SelectPose(TestResult(), "", kCameraX, "results/r.json"),
          SelectPose(TestResult(), "000007", kCameraX, "results/r.json")};
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/export_test_" + name;
  std::ofstream(path) << text;
  return path;
}

// Largest round-trip errors seen, printed at the end of each test that measures them.
struct RoundTrip {
  double pixel = 0.0;   // px
  double ground = 0.0;  // m
  void Pixel(const Eigen::Vector2d& got, const Eigen::Vector2d& want) {
    const double e = (got - want).norm();
    pixel = std::max(pixel, e);
    EXPECT_LT(e, kPixelTolerance) << "got " << got.transpose() << ", want " << want.transpose();
  }
  void Ground(const Eigen::Vector3d& got, const Eigen::Vector3d& want) {
    const double e = (got - want).norm();
    ground = std::max(ground, e);
    EXPECT_LT(e, 1e-12) << "got " << got.transpose() << ", want " << want.transpose();
  }
  void Print(const std::string& what) const {
    std::printf("%s: largest round-trip error %.3g px, %.3g m\n", what.c_str(), pixel, ground);
  }
};

TEST(OpenCvExport, FileStorageReadsItAndProjectPointsAgrees) {
  RoundTrip trip;
  for (const ExportedPose& e : TestPoses()) {
    const std::string path = WriteTemp("opencv.yml", OpenCvExportYaml(e));
    cv::FileStorage fs(path, cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    EXPECT_EQ(static_cast<std::string>(fs["format"]), "groundcal-export");
    EXPECT_EQ(static_cast<std::string>(fs["pose_of"]), e.of);
    EXPECT_EQ(static_cast<double>(fs["pose"]["roll"]), e.pose.roll);
    EXPECT_EQ(static_cast<double>(fs["pose"]["x"]), e.ground_from_camera.translation.x());
    EXPECT_EQ(static_cast<double>(fs["sigma"]["pitch"]), e.sigma->pitch);
    // Held numbers have no sigma: NaN (.Nan), never 0 (which an absent key would read as).
    EXPECT_EQ(std::isnan(static_cast<double>(fs["sigma"]["yaw"])), e.of == "mount");
    EXPECT_FALSE(fs["sigma"]["yaw"].empty());
    cv::Mat rvec, tvec, m, inverse;
    fs["rvec"] >> rvec;
    fs["tvec"] >> tvec;
    fs["ground_from_camera"] >> m;
    fs["camera_from_ground"] >> inverse;
    ASSERT_EQ(rvec.total(), 3u);
    ASSERT_EQ(tvec.total(), 3u);
    ASSERT_EQ(m.rows, 4);
    ASSERT_EQ(m.cols, 4);
    ASSERT_EQ(inverse.rows, 4);
    // Bit for bit: written with 17 significant digits.
    const Eigen::Matrix4d want = GroundFromCameraMatrix(e.ground_from_camera);
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) EXPECT_EQ(m.at<double>(i, j), want(i, j));
    }
    // OpenCV's own projection of the ground points with rvec, tvec.
    std::vector<cv::Point3d> ground;
    for (const Eigen::Vector2d& p : GroundPoints()) ground.emplace_back(p.x(), p.y(), 0.0);
    const CameraIntrinsics c = TestCamera();
    const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
    std::vector<cv::Point2d> pixels;
    cv::projectPoints(ground, rvec, tvec, k, cv::noArray(), pixels);
    for (std::size_t i = 0; i < ground.size(); ++i) {
      const Eigen::Vector2d want_pixel = Pixel(e.ground_from_camera, GroundPoints()[i]);
      trip.Pixel(Eigen::Vector2d(pixels[i].x, pixels[i].y), want_pixel);
      // And through the 4x4 camera_from_ground.
      const cv::Mat pc = inverse * cv::Mat(cv::Vec4d(ground[i].x, ground[i].y, 0.0, 1.0));
      const cv::Vec3d h = k * cv::Vec3d(pc.at<double>(0), pc.at<double>(1), pc.at<double>(2));
      trip.Pixel(Eigen::Vector2d(h[0] / h[2], h[1] / h[2]), want_pixel);
    }
    // Camera points to the ground through ground_from_camera.
    for (const Eigen::Vector3d& p : CameraPoints()) {
      const cv::Mat pg = m * cv::Mat(cv::Vec4d(p.x(), p.y(), p.z(), 1.0));
      trip.Ground(Eigen::Vector3d(pg.at<double>(0), pg.at<double>(1), pg.at<double>(2)),
                  e.ground_from_camera.rotation * p + e.ground_from_camera.translation);
    }
  }
  trip.Print("opencv");
}

TEST(JsonExport, NlohmannReadsTheMatrices) {
  RoundTrip trip;
  for (const ExportedPose& e : TestPoses()) {
    const nlohmann::json j = nlohmann::json::parse(ExportJson(e));
    EXPECT_EQ(j.at("format"), "groundcal-export");
    EXPECT_EQ(j.at("pose_of"), e.of);
    EXPECT_EQ(j.at("pose").at("x").get<double>(), e.ground_from_camera.translation.x());
    // A held number's sigma is null (not observed).
    EXPECT_EQ(j.at("sigma").at("lateral").is_null(), e.of == "mount");
    Eigen::Matrix4d m, inverse;
    for (int i = 0; i < 4; ++i) {
      for (int k = 0; k < 4; ++k) {
        m(i, k) = j.at("ground_from_camera").at(i).at(k).get<double>();
        inverse(i, k) = j.at("camera_from_ground").at(i).at(k).get<double>();
      }
    }
    EXPECT_EQ(m, GroundFromCameraMatrix(e.ground_from_camera));  // bit for bit
    EXPECT_EQ(inverse, CameraFromGroundMatrix(e.ground_from_camera));
    for (const Eigen::Vector2d& g : GroundPoints()) {
      const Eigen::Vector4d pc = inverse * Eigen::Vector4d(g.x(), g.y(), 0.0, 1.0);
      const Eigen::Vector3d h = TestCamera().K() * pc.head<3>();
      trip.Pixel(h.head<2>() / h.z(), Pixel(e.ground_from_camera, g));
    }
    for (const Eigen::Vector3d& p : CameraPoints()) {
      trip.Ground((m * p.homogeneous()).head<3>(),
                  e.ground_from_camera.rotation * p + e.ground_from_camera.translation);
    }
  }
  trip.Print("json");
}

// Reads ROS's YAML (PyYAML) or URDF (xml.etree) and maps the points through what it read:
// prints "frames PARENT CHILD", then per ground point "pixel I J" (ground -> base_link ->
// camera -> K), per camera point "ground X Y Z" (camera -> base_link -> ground); for ROS, the
// same again through the static_transform_publisher command line ("pixel-command").
constexpr const char* kReadBack = R"PY(
import math, shlex, sys
fmt, path = sys.argv[1], sys.argv[2]
fx, fy, cx, cy, bx, by, bz = map(float, sys.argv[3:10])
ground = [tuple(map(float, p.split(','))) for p in sys.argv[10].split(';')]
camera = [tuple(map(float, p.split(','))) for p in sys.argv[11].split(';')]

def quaternion_matrix(x, y, z, w):
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]

def rpy_matrix(r, p, y):  # URDF: Rz(y) Ry(p) Rx(r)
    cr, sr, cp, sp, cy_, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rz = [[cy_, -sy, 0], [sy, cy_, 0], [0, 0, 1]]
    ry = [[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]
    rx = [[1, 0, 0], [0, cr, -sr], [0, sr, cr]]
    mul = lambda a, b: [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return mul(rz, mul(ry, rx))

def report(tag, R, t):
    for gx, gy in ground:
        pb = (gx - bx - t[0], gy - by - t[1], 0.0 - bz - t[2])
        pc = [sum(R[k][i] * pb[k] for k in range(3)) for i in range(3)]  # R^T (p - t)
        print(tag, repr(fx * pc[0] / pc[2] + cx), repr(fy * pc[1] / pc[2] + cy))
    for p in camera:
        pb = [sum(R[i][k] * p[k] for k in range(3)) + t[i] for i in range(3)]
        print('ground', repr(pb[0] + bx), repr(pb[1] + by), repr(pb[2] + bz))

if fmt == 'ros':
    import yaml
    d = yaml.safe_load(open(path))
    print('frames', d['header']['frame_id'], d['child_frame_id'])
    tr, q = d['transform']['translation'], d['transform']['rotation']
    assert all(isinstance(v, float) for v in list(tr.values()) + list(q.values()))
    report('pixel', quaternion_matrix(q['x'], q['y'], q['z'], q['w']), (tr['x'], tr['y'], tr['z']))
    args = shlex.split(d['static_transform_publisher'])
    assert args[:4] == ['ros2', 'run', 'tf2_ros', 'static_transform_publisher'], args
    named = dict(zip(args[4::2], args[5::2]))
    assert sorted(named) == sorted(['--x', '--y', '--z', '--qx', '--qy', '--qz', '--qw',
                                    '--frame-id', '--child-frame-id']), named
    print('frames-command', named['--frame-id'], named['--child-frame-id'])
    v = {k: float(named[k]) for k in ['--x', '--y', '--z', '--qx', '--qy', '--qz', '--qw']}
    report('pixel-command', quaternion_matrix(v['--qx'], v['--qy'], v['--qz'], v['--qw']),
           (v['--x'], v['--y'], v['--z']))
elif fmt == 'urdf':
    import xml.etree.ElementTree as ET
    robot = ET.parse(path).getroot()
    assert robot.tag == 'robot'
    joints = robot.findall('joint')
    assert len(joints) == 1 and joints[0].get('type') == 'fixed'
    j = joints[0]
    print('frames', j.find('parent').get('link'), j.find('child').get('link'))
    links = sorted(l.get('name') for l in robot.findall('link'))
    assert links == sorted([j.find('parent').get('link'), j.find('child').get('link')]), links
    origin = j.find('origin')
    xyz = [float(v) for v in origin.get('xyz').split()]
    rpy = [float(v) for v in origin.get('rpy').split()]
    print('rpy', *map(repr, rpy))
    report('pixel', rpy_matrix(*rpy), xyz)
elif fmt == 'camera_info':
    import yaml
    d = yaml.safe_load(open(path))
    print('keys', *d.keys())
    print('camera_matrix', *map(repr, d['camera_matrix']['data']))
    print('distortion', d['distortion_model'], *map(repr, d['distortion_coefficients']['data']))
    print('sizes', d['image_width'], d['image_height'], d['camera_matrix']['rows'],
          d['camera_matrix']['cols'], d['distortion_coefficients']['cols'],
          d['projection_matrix']['rows'], d['projection_matrix']['cols'])
)PY";

// Runs the script with Debian's python3 on `path`; its output lines, split at spaces.
std::vector<std::vector<std::string>> ReadBack(const std::string& format, const std::string& path,
                                               const RobotFrames& frames) {
  const std::string script = WriteTemp("read_back.py", kReadBack);
  const CameraIntrinsics c = TestCamera();
  const auto number = [](double v) {
    char text[40];
    std::snprintf(text, sizeof(text), "%.17g", v);
    return std::string(text);
  };
  std::string ground, camera;
  for (const Eigen::Vector2d& p : GroundPoints()) {
    ground += (ground.empty() ? "" : ";") + number(p.x()) + "," + number(p.y());
  }
  for (const Eigen::Vector3d& p : CameraPoints()) {
    camera +=
        (camera.empty() ? "" : ";") + number(p.x()) + "," + number(p.y()) + "," + number(p.z());
  }
  const Eigen::Vector3d& b = frames.base_link_in_ground;
  std::string command = "/usr/bin/python3 '" + script + "' " + format + " '" + path + "'";
  for (const double v : {c.fx, c.fy, c.cx, c.cy, b.x(), b.y(), b.z()}) command += " " + number(v);
  command += " '" + ground + "' '" + camera + "' 2>&1";
  std::FILE* pipe = ::popen(command.c_str(), "r");
  EXPECT_NE(pipe, nullptr) << command;
  std::string output;
  if (pipe) {
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0;) {
      output.append(buffer, n);
    }
    EXPECT_EQ(::pclose(pipe), 0) << command << "\n" << output;
  }
  std::vector<std::vector<std::string>> lines;
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::vector<std::string> split;
    for (std::string w; words >> w;) split.push_back(w);
    if (!split.empty()) lines.push_back(split);
  }
  return lines;
}

// Checks the `tag` lines of ReadBack (one pixel per ground point) and the "ground" lines that
// follow them (one per camera point) against groundcal's projection and GroundFromCamera.
void CheckPoints(const std::vector<std::vector<std::string>>& lines, const std::string& tag,
                 const ExportedPose& e, RoundTrip* trip) {
  std::size_t k = 0;
  while (k < lines.size() && lines[k][0] != tag) ++k;
  std::size_t pixels = 0, grounds = 0;
  for (; k < lines.size() && lines[k][0] == tag && lines[k].size() == 3; ++k, ++pixels) {
    ASSERT_LT(pixels, GroundPoints().size());
    trip->Pixel(Eigen::Vector2d(std::stod(lines[k][1]), std::stod(lines[k][2])),
                Pixel(e.ground_from_camera, GroundPoints()[pixels]));
  }
  for (; k < lines.size() && lines[k][0] == "ground" && lines[k].size() == 4; ++k, ++grounds) {
    ASSERT_LT(grounds, CameraPoints().size());
    const Eigen::Vector3d& p = CameraPoints()[grounds];
    trip->Ground(
        Eigen::Vector3d(std::stod(lines[k][1]), std::stod(lines[k][2]), std::stod(lines[k][3])),
        e.ground_from_camera.rotation * p + e.ground_from_camera.translation);
  }
  EXPECT_EQ(pixels, GroundPoints().size()) << tag;
  EXPECT_EQ(grounds, CameraPoints().size()) << tag;
}

bool HasLine(const std::vector<std::vector<std::string>>& lines,
             const std::vector<std::string>& want) {
  return std::find(lines.begin(), lines.end(), want) != lines.end();
}

TEST(RosExport, PyYamlReadsTheTransformAndTheCommandLine) {
  RoundTrip trip;
  for (const ExportedPose& e : TestPoses()) {
    for (const RobotFrames& frames : {TestFrames(), RobotFrames{}}) {
      const std::string path = WriteTemp("ros.yaml", RosTransformYaml(e, frames));
      const auto lines = ReadBack("ros", path, frames);
      EXPECT_TRUE(HasLine(lines, {"frames", frames.parent, frames.camera}));
      EXPECT_TRUE(HasLine(lines, {"frames-command", frames.parent, frames.camera}));
      CheckPoints(lines, "pixel", e, &trip);
      CheckPoints(lines, "pixel-command", e, &trip);
    }
  }
  trip.Print("ros");
}

TEST(UrdfExport, XmlEtreeReadsTheJointAndItsRpy) {
  RoundTrip trip;
  for (const ExportedPose& e : TestPoses()) {
    const RobotFrames frames = TestFrames();
    const std::string path = WriteTemp("camera.urdf", UrdfJointXml(e, frames));
    const auto lines = ReadBack("urdf", path, frames);
    EXPECT_TRUE(HasLine(lines, {"frames", "base_link", "front_camera_optical_frame"}));
    CheckPoints(lines, "pixel", e, &trip);
    // The rpy read composes (fixed axes X, then Y, then Z) to R_gc.
    const auto rpy = std::find_if(lines.begin(), lines.end(),
                                  [](const std::vector<std::string>& l) { return l[0] == "rpy"; });
    ASSERT_NE(rpy, lines.end());
    ASSERT_EQ(rpy->size(), 4u);
    EXPECT_TRUE(
        MatrixNear(FixedAxisXyz(std::stod((*rpy)[1]), std::stod((*rpy)[2]), std::stod((*rpy)[3])),
                   e.ground_from_camera.rotation, 1e-15));
  }
  trip.Print("urdf");
}

TEST(CameraInfoExport, RosLayoutAndReadCameraFileGivesTheCameraBack) {
  const std::vector<std::string> keys = {"keys",
                                         "image_width",
                                         "image_height",
                                         "camera_name",
                                         "camera_matrix",
                                         "distortion_model",
                                         "distortion_coefficients",
                                         "rectification_matrix",
                                         "projection_matrix"};
  struct Case {
    std::vector<double> distortion;
    const char* model;
    std::size_t written;
  };
  const std::vector<Case> cases = {
      {{}, "plumb_bob", 5},
      {{-0.12, 0.03, 0.0005, -0.0003}, "plumb_bob", 5},
      {{-0.26637260909660682, -0.038588898922304653, 0.0017831947042852964, -0.00028122100441115472,
        0.23839153080878486},
       "plumb_bob",
       5},
      {{0.1, -0.02, 0.001, 0.0002, 0.003, 0.09, -0.01, 0.002}, "rational_polynomial", 8},
      {{0.1, -0.02, 0.001, 0.0002, 0.003, 0.09, -0.01, 0.002, 0, 0, 0, 0},
       "rational_polynomial",
       8}};
  for (const Case& c : cases) {
    CameraIntrinsics camera = TestCamera();
    camera.distortion = c.distortion;
    const std::string path = WriteTemp("camera_info.yaml", CameraInfoYaml(camera, "front"));
    const CameraIntrinsics back = ReadCameraFile(path);
    EXPECT_EQ(back.width, camera.width);
    EXPECT_EQ(back.height, camera.height);
    EXPECT_EQ(back.fx, camera.fx);
    EXPECT_EQ(back.fy, camera.fy);
    EXPECT_EQ(back.cx, camera.cx);
    EXPECT_EQ(back.cy, camera.cy);
    std::vector<double> padded = c.distortion;
    padded.resize(c.written, 0.0);
    EXPECT_EQ(back.distortion, padded);
    const auto lines = ReadBack("camera_info", path, RobotFrames{});
    EXPECT_TRUE(HasLine(lines, keys));
    ASSERT_GE(lines.size(), 3u);
    EXPECT_EQ(lines[2][1], c.model);
    EXPECT_EQ(lines[2].size(), 2 + c.written);
    EXPECT_TRUE(
        HasLine(lines, {"sizes", "1280", "720", "3", "3", std::to_string(c.written), "3", "4"}));
  }
  // ROS has no model for a thin prism or a tilted sensor.
  CameraIntrinsics camera = TestCamera();
  camera.distortion = {0.1, -0.02, 0.001, 0.0002, 0.003, 0.09, -0.01, 0.002, 0.001, 0, 0, 0};
  EXPECT_THROW(CameraInfoYaml(camera, "front"), InputError);
  EXPECT_THROW(CameraInfoYaml(TestCamera(), "my camera"), InputError);
}

}  // namespace
}  // namespace groundcal
