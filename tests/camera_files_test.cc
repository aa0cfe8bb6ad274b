// Tests of ReadCameraFile (src/io/camera_io.cc): the three formats of dataset-format.md's
// "Camera files" (OpenCV's calibration YAML/XML/JSON, ROS camera_info YAML, a dataset's camera
// object as JSON), told by content; the limits it shares with ReadOpenCvIntrinsics; bad files.
// The samples are in tests/data/cameras/ (left-*: opencv-doc's left_intrinsics.yml in each
// format, by hand).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::SourcePath;

const char kOpenCvSample[] = "/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml";

std::string Camera(const std::string& name) { return SourcePath("tests/data/cameras/" + name); }

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/camera_files_" + name;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The message of the InputError that ReadCameraFile(path) throws ("" and a failure when none).
std::string ErrorOf(const std::string& path) {
  try {
    ReadCameraFile(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": not an InputError: " << e.what();
  }
  return "";
}

void ExpectSameCamera(const CameraIntrinsics& a, const CameraIntrinsics& b,
                      const std::string& what) {
  EXPECT_EQ(a.width, b.width) << what;
  EXPECT_EQ(a.height, b.height) << what;
  EXPECT_EQ(a.fx, b.fx) << what;
  EXPECT_EQ(a.fy, b.fy) << what;
  EXPECT_EQ(a.cx, b.cx) << what;
  EXPECT_EQ(a.cy, b.cy) << what;
  EXPECT_EQ(a.distortion, b.distortion) << what;
}

// opencv-doc's left camera.
CameraIntrinsics LeftCamera() {
  CameraIntrinsics camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 5.3591573396163199e+02;
  camera.cx = 3.4228315473308373e+02;
  camera.cy = 2.3557082909788173e+02;
  camera.distortion = {-2.6637260909660682e-01, -3.8588898922304653e-02, 1.7831947042852964e-03,
                       -2.8122100441115472e-04, 2.3839153080878486e-01};
  return camera;
}

TEST(CameraFiles, TheThreeFormatsGiveTheSameCamera) {
  const CameraIntrinsics left = LeftCamera();
  for (const std::string name :
       {"left-opencv.yml", "left-ros.yaml", "left-camera.json", "left-camera-json.yml"}) {
    ExpectSameCamera(ReadCameraFile(Camera(name)), left, name);
  }
  // ReadOpenCvIntrinsics reads its own format as before.
  ExpectSameCamera(ReadOpenCvIntrinsics(Camera("left-opencv.yml")), left, "ReadOpenCvIntrinsics");
}

TEST(CameraFiles, OpenCvDocSampleGivesTheSameCamera) {
  if (!std::filesystem::exists(kOpenCvSample)) GTEST_SKIP() << kOpenCvSample << " is not here";
  ExpectSameCamera(ReadCameraFile(kOpenCvSample), LeftCamera(), kOpenCvSample);
  ExpectSameCamera(ReadCameraFile(kOpenCvSample), ReadOpenCvIntrinsics(kOpenCvSample),
                   "ReadOpenCvIntrinsics");
}

TEST(CameraFiles, RationalPolynomialHasEightCoefficients) {
  const CameraIntrinsics camera = ReadCameraFile(Camera("rational-ros.yaml"));
  EXPECT_EQ(camera.width, 1280);
  EXPECT_EQ(camera.height, 720);
  EXPECT_EQ(camera.fx, 900.5);
  EXPECT_EQ(camera.fy, 901.0);
  EXPECT_EQ(camera.cx, 640.25);
  EXPECT_EQ(camera.cy, 360.75);
  EXPECT_EQ(camera.distortion,
            (std::vector<double>{-0.12, 0.015, 0.0005, -0.0003, 0.001, 0.02, -0.003, 0.0004}));
}

// The content decides, not the extension: ROS YAML named .json, JSON named .yml (above), XML
// named .yaml, and OpenCV's YAML without its "%YAML:1.0" header.
TEST(CameraFiles, FormatIsToldByContent) {
  const CameraIntrinsics left = LeftCamera();
  const std::string ros_as_json = TempPath("ros.json");
  WriteText(ros_as_json, ReadText(Camera("left-ros.yaml")));
  ExpectSameCamera(ReadCameraFile(ros_as_json), left, "ROS YAML named .json");
  std::filesystem::remove(ros_as_json);

  const cv::Mat k = (cv::Mat_<double>(3, 3) << left.fx, 0, left.cx, 0, left.fy, left.cy, 0, 0, 1);
  const cv::Mat d(left.distortion, true);
  for (const std::string extension : {"xml", "json", "yml"}) {
    const std::string written = TempPath("written." + extension);
    {
      cv::FileStorage fs(written, cv::FileStorage::WRITE);
      fs << "image_width" << 640 << "image_height" << 480 << "camera_matrix" << k
         << "distortion_coefficients" << d;
    }
    const std::string renamed = TempPath("written-" + extension + ".yaml");
    WriteText(renamed, ReadText(written));
    ExpectSameCamera(ReadCameraFile(renamed), left, "OpenCV " + extension + " named .yaml");
    std::filesystem::remove(written);
    std::filesystem::remove(renamed);
  }

  std::string headerless = ReadText(Camera("left-opencv.yml"));
  headerless.erase(0, headerless.find("---\n") + 4);
  ASSERT_EQ(headerless.rfind("image_width", 0), 0u);
  const std::string path = TempPath("headerless.yml");
  WriteText(path, "\xEF\xBB\xBF\n" + headerless);  // and a byte order mark
  ExpectSameCamera(ReadCameraFile(path), left, "OpenCV YAML without its header");
  std::filesystem::remove(path);
}

// Each bad sample of tests/data/cameras/bad/ names the file and the key.
TEST(CameraFiles, BadFilesSayWhatIsWrong) {
  const std::string ros = " (ROS camera_info)";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"ros-equidistant.yaml",
       "distortion_model: \"equidistant\" is not supported: groundcal reads plumb_bob (5 "
       "coefficients) and rational_polynomial (8), OpenCV's pinhole model" +
           ros},
      {"ros-rational-five-coefficients.yaml",
       "distortion_coefficients.data: rational_polynomial has 8 coefficients (k1, k2, p1, p2, "
       "k3, k4, k5, k6), got 5" +
           ros},
      {"ros-no-image-width.yaml", "image_width: missing required key" + ros},
      {"ros-skewed.yaml", "camera_matrix.data[1]: a skewed camera matrix is not supported" + ros},
      {"ros-rows-cols-disagree.yaml",
       "distortion_coefficients: rows x cols is 4, but data has 5 numbers" + ros},
      {"json-unknown-key.json",
       "f: unknown key (known keys here: cx, cy, distortion, fx, fy, height, width; keys of your "
       "own "
       "must start with \"x-\")"},
      {"json-negative-fy.json", "fy: must be > 0, got -535.915733961632"},
      {"json-truncated.json",
       "(root): invalid JSON at line 1, column 42: syntax error while parsing object - unexpected "
       "end of input; expected '}'"},
  };
  for (const auto& [name, message] : cases) {
    const std::string path = Camera("bad/" + name);
    EXPECT_EQ(ErrorOf(path), path + ": " + message) << name;
  }
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(Camera("bad"))) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, cases.size()) << "a file of tests/data/cameras/bad/ that is not tested";
}

TEST(CameraFiles, EmptyFilesAndWholeDatasets) {
  const std::string empty = TempPath("empty.yml");
  WriteText(empty, "");
  EXPECT_EQ(ErrorOf(empty), empty + ": not a camera file: the file is empty");
  WriteText(empty, " \n\t\n");
  EXPECT_EQ(ErrorOf(empty), empty + ": not a camera file: the file is empty (white space only)");
  std::filesystem::remove(empty);
  const std::string dataset = SourcePath("tests/data/good/minimal.json");
  EXPECT_EQ(ErrorOf(dataset),
            dataset +
                ": (root): a whole groundcal file; a camera file holds a dataset's camera object "
                "alone ({\"width\": ..., \"fx\": ...})");
}

// The limits of ReadOpenCvIntrinsics hold whatever the format.
TEST(CameraFiles, LimitsHoldForEveryFormat) {
  const std::string path = TempPath("limits.yml");
  std::string ros = ReadText(Camera("left-ros.yaml"));
  WriteText(path, ros.substr(0, 20) + std::string(1, '\0') + ros.substr(20));
  EXPECT_EQ(ErrorOf(path),
            path +
                ": not a camera file: a NUL byte (0x00) at byte 20 (OpenCV calibration files "
                "are text)");
  WriteText(path, ros + "# " + std::string(1 << 20, 'x') + "\n");
  EXPECT_EQ(ErrorOf(path).rfind(path + ": the camera file is longer than 1048576 bytes", 0), 0u);
  WriteText(path, "a: " + std::string(100, '[') + std::string(100, ']') + "\n" + ros);
  EXPECT_EQ(ErrorOf(path).rfind(path + ": line 1: nested deeper than 64 levels", 0), 0u)
      << ErrorOf(path);
  WriteText(path, std::string(100, '[') + std::string(100, ']'));
  EXPECT_NE(ErrorOf(path).find("nested deeper than 64"), std::string::npos) << ErrorOf(path);
  // A ROS matrix of a wrong size, and numbers that are not numbers.
  std::string text = ros;
  text.replace(text.find("data: [535.91573396163199, 0,"), 29, "data: [535.91573396163199, x,");
  WriteText(path, text);
  EXPECT_EQ(ErrorOf(path), path + ": camera_matrix.data[1]: expected a number (ROS camera_info)");
  text = ros;
  text.replace(text.find(", 0, 0, 1]"), 10, ", 0, 0]");
  WriteText(path, text);
  EXPECT_EQ(ErrorOf(path),
            path + ": camera_matrix.data: expected 9 numbers, got 8 (ROS camera_info)");
  std::filesystem::remove(path);
  EXPECT_NE(ErrorOf("/nonexistent/camera.yaml").find("No such file"), std::string::npos);
}

// The camera read is checked: a ROS camera whose focal length gives no plausible field of view.
TEST(CameraFiles, CameraIsChecked) {
  const std::string path = TempPath("checked.yaml");
  std::string text = ReadText(Camera("left-ros.yaml"));
  text.replace(text.find("data: [535.91573396163199"), 25, "data: [5.3591573396163199");
  WriteText(path, text);
  const std::string message = ErrorOf(path);
  EXPECT_EQ(message.rfind(path + ": camera.fy: fx / fy = 0.01 is implausible", 0), 0u) << message;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace groundcal
