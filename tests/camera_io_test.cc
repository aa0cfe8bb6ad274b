// Tests of the OpenCV camera file reader (ReadOpenCvIntrinsics, src/io/camera_io.cc): the three
// formats OpenCV writes, and the limits it puts around cv::FileStorage, whose parsers bound
// neither the input nor the nesting (100 000 nested brackets crash them).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <thread>

#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "test_util.h"

namespace groundcal {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/camera_io_" + name;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// The message of the InputError that reading `path` throws ("" and a failure when none).
std::string ErrorOf(const std::string& path) {
  try {
    ReadOpenCvIntrinsics(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": not an InputError: " << e.what();
  }
  return "";
}

// A calibration file as OpenCV's calibration sample writes it, in YAML.
const char kCalibration[] = R"(%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 500., 0., 320., 0., 510., 240., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.1, 0.01, 0., 0., 0. ]
)";

TEST(CameraIo, ReadsWhatOpenCvWritesInItsThreeFormats) {
  const cv::Mat k = (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 510, 240, 0, 0, 1);
  const cv::Mat d = (cv::Mat_<double>(1, 5) << -0.1, 0.01, 0, 0, 0.001);
  for (const std::string extension : {"yml", "xml", "json"}) {
    const std::string path = TempPath("written." + extension);
    {
      cv::FileStorage fs(path, cv::FileStorage::WRITE);
      fs << "image_width" << 640 << "image_height" << 480 << "camera_matrix" << k
         << "distortion_coefficients" << d;
    }
    const CameraIntrinsics camera = ReadOpenCvIntrinsics(path);
    EXPECT_EQ(camera.width, 640) << extension;
    EXPECT_EQ(camera.fy, 510.0) << extension;
    EXPECT_EQ(camera.cx, 320.0) << extension;
    EXPECT_EQ(camera.distortion, (std::vector<double>{-0.1, 0.01, 0, 0, 0.001})) << extension;
    std::filesystem::remove(path);
  }
}

// OpenCV asserted on /dev/zero ("Assertion failed) buf"); it is refused as what it is.
TEST(CameraIo, DevZeroIsRefusedAsNotText) {
  if (!std::filesystem::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  EXPECT_EQ(ErrorOf("/dev/zero"),
            "/dev/zero: not a camera file: a NUL byte (0x00) at byte 0 (OpenCV calibration files "
            "are text)");
}

// 100 000 nested brackets or elements overflowed OpenCV's recursive parsers' stack: a
// segmentation fault, in YAML, JSON and XML alike. Refused before OpenCV parses; 60 levels of
// the user's own data still read.
TEST(CameraIo, DeepNestingIsRefusedBeforeOpenCvParses) {
  const int depth = 100000;
  const std::string yaml = std::string(kCalibration) + "x-deep: " + std::string(depth, '[') +
                           std::string(depth, ']') + "\n";
  const std::string json = "{\"x\": " + std::string(depth, '[') + std::string(depth, ']') + "}\n";
  std::string xml = "<?xml version=\"1.0\"?>\n<opencv_storage>\n";
  for (int i = 0; i < depth; ++i) xml += "<a>";
  for (int i = 0; i < depth; ++i) xml += "</a>";
  xml += "\n</opencv_storage>\n";
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"deep.yml", yaml},
                                   {"deep.json", json},
                                   {"deep.xml", xml}}) {
    const std::string path = TempPath(name);
    WriteText(path, text);
    const std::string message = ErrorOf(path);
    EXPECT_NE(message.find(path + ": line "), std::string::npos) << message;
    EXPECT_NE(message.find("nested deeper than 64 levels"), std::string::npos) << message;
    std::filesystem::remove(path);
  }
  const std::string fine = TempPath("fine.yml");
  WriteText(fine, std::string(kCalibration) + "x-deep: " + std::string(60, '[') + "1" +
                      std::string(60, ']') + "\n");
  EXPECT_EQ(ReadOpenCvIntrinsics(fine).fx, 500.0);
  std::filesystem::remove(fine);
}

// A file over 1 MiB (here a valid calibration with a 2 MiB comment, which OpenCV read and
// accepted) is refused before it is read.
TEST(CameraIo, FileOverTheLimitIsRefusedUnread) {
  const std::string path = TempPath("large.yml");
  WriteText(path, std::string(kCalibration) + "# " + std::string(2 << 20, 'c') + "\n");
  const std::string message = ErrorOf(path);
  EXPECT_EQ(message.rfind(path + ": the camera file is longer than 1048576 bytes (1 MiB, the limit "
                                 "for a camera file); the file has ",
                          0),
            0u)
      << message;
  std::filesystem::remove(path);
}

// A FIFO (`<(cat file)`) is read, up to the limit.
TEST(CameraIo, FifoIsReadUpToTheLimit) {
  std::signal(SIGPIPE, SIG_IGN);  // the reader stops before the writer is done
  const std::string path = TempPath("fifo.yml");
  for (const bool large : {false, true}) {
    std::filesystem::remove(path);
    ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
    const std::string text =
        std::string(kCalibration) + (large ? "# " + std::string(3 << 20, 'c') + "\n" : "");
    std::thread writer([&] { std::ofstream(path, std::ios::binary) << text; });
    if (large) {
      EXPECT_EQ(ErrorOf(path), path +
                                   ": the camera file is longer than 1048576 bytes (1 MiB, the "
                                   "limit for a camera file)");
    } else {
      EXPECT_EQ(ReadOpenCvIntrinsics(path).fy, 510.0);
    }
    writer.join();
  }
  std::filesystem::remove(path);
}

// OpenCV allocates the declared rows x cols before it counts the data: 10^5 x 10^5 asked for
// 80 GB (a cv::Exception "Insufficient memory", or the memory itself where it is there).
TEST(CameraIo, MatrixDeclaringAHugeSizeIsRefusedBeforeAllocation) {
  const std::string path = TempPath("huge.yml");
  std::string text = kCalibration;
  text.replace(text.find("rows: 3"), 7, "rows: 100000");
  text.replace(text.find("cols: 3"), 7, "cols: 100000");
  WriteText(path, text);
  EXPECT_EQ(ErrorOf(path), path + ": camera_matrix: the matrix declares more than 9 elements");
  std::filesystem::remove(path);
}

// A size that is not an integer: OpenCV read `cols: x` as INT_MAX and allocated 16 GiB for a
// 300-byte file (48 GiB for the camera matrix's `rows: x`); a real was rounded (fuzz finding F2:
// tests/data/fuzz/camera/). The plain build only reserved the memory, the sanitizers aborted.
TEST(CameraIo, MatrixSizeThatIsNotAnIntegerIsRefused) {
  const std::string dir = testing::SourcePath("tests/data/fuzz/camera/");
  EXPECT_EQ(ErrorOf(dir + "matrix-cols-not-a-number.yml"),
            dir +
                "matrix-cols-not-a-number.yml: distortion_coefficients.cols: expected an "
                "integer matrix size");
  EXPECT_EQ(ErrorOf(dir + "matrix-cols-real.yml"),
            dir +
                "matrix-cols-real.yml: distortion_coefficients.cols: expected an integer "
                "matrix size");
  EXPECT_EQ(ErrorOf(dir + "camera-matrix-rows-not-a-number.yml"),
            dir +
                "camera-matrix-rows-not-a-number.yml: camera_matrix.rows: expected an integer "
                "matrix size");
}

// OpenCV's YAML parser never returns on these (found by the camera harness; the shape check of
// yaml_shape.h refuses them before it parses).
TEST(CameraIo, YamlThatOpenCvLoopsOnIsRefused) {
  const std::string dir = testing::SourcePath("tests/data/fuzz/camera/");
  for (const char* name :
       {"yaml-root-indented-opencv-loops-minimal.yml", "yaml-root-indented-opencv-loops.yml"}) {
    const std::string error = ErrorOf(dir + name);
    EXPECT_EQ(error.rfind(dir + name + ": line ", 0), 0u) << error;
    EXPECT_NE(error.find(": the first entry is indented"), std::string::npos) << error;
  }
}

// OpenCV's base64 decoder did not return on a `!!binary` value inside a ROS file's matrix data
// (found by the camera harness: ReadCameraFile, in the Release build too); no camera file holds
// base64 data, which is refused in every format before OpenCV parses.
TEST(CameraIo, Base64DataIsRefused) {
  const std::string dir = testing::SourcePath("tests/data/fuzz/camera/");
  const std::string ros = dir + "yaml-binary-tag-opencv-loops.yml";
  const std::string json = TempPath("base64.json");
  WriteText(json, "{\"camera_matrix\": \"$base64$AAAA\"}");
  for (const auto& [path, marker] :
       {std::pair<std::string, std::string>{ros, "!!binary"}, {json, "$base64$"}}) {
    const std::string expected = path + ": base64 data (" + marker +
                                 ") is not read: a camera file holds its numbers as text";
    EXPECT_EQ(ErrorOf(path), expected);
    try {
      ReadCameraFile(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.what(), expected);
    }
  }
  std::filesystem::remove(json);
}

// A 3x3 camera matrix of two channels was read as if it had one (every other number).
TEST(CameraIo, CameraMatrixOfTwoChannelsIsRefused) {
  const std::string path = TempPath("channels.yml");
  std::string text = kCalibration;
  text.replace(text.find("dt: d"), 5, "dt: \"2d\"");
  text.replace(text.find("0., 0., 1. ]"), 12, "0., 0., 1., 1, 1, 1, 1, 1, 1, 1, 1, 1 ]");
  WriteText(path, text);
  EXPECT_EQ(ErrorOf(path), path + ": camera_matrix: missing or not 3x3 (of one channel)");
  std::filesystem::remove(path);
}

// Issue #27 (smaller): a camera matrix with K[2][2] = 0 or 2, or K[1][0] != 0, was accepted
// (the pixels then mean another camera); `image_width: 960.5` was read as 960, "abc" as
// 2147483647 pixels, and a missing width said "got 0"; a key given twice passed (OpenCV keeps
// one). Each is refused, naming the file and the key.
TEST(CameraIo, TheCameraMatrixAndTheImageSizeAreReadStrictly) {
  const std::string path = TempPath("strict.yml");
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string text = kCalibration;
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    WriteText(path, text);
    return ErrorOf(path);
  };
  const std::string matrix = "0., 510., 240., 0., 0., 1. ]";
  EXPECT_EQ(with(matrix, "0., 510., 240., 0., 0., 0. ]"),
            path +
                ": camera_matrix: not a camera matrix: element (2, 2) is 0, expected 1 ([fx, "
                "0, cx; 0, fy, cy; 0, 0, 1])");
  EXPECT_EQ(with(matrix, "0., 510., 240., 0., 0., 2. ]"),
            path +
                ": camera_matrix: not a camera matrix: element (2, 2) is 2, expected 1 ([fx, "
                "0, cx; 0, fy, cy; 0, 0, 1])");
  EXPECT_EQ(with(matrix, "0.5, 510., 240., 0., 0., 1. ]"),
            path +
                ": camera_matrix: not a camera matrix: element (1, 0) is 0.5, expected 0 ([fx, "
                "0, cx; 0, fy, cy; 0, 0, 1])");
  EXPECT_EQ(with(matrix, "0., 510., 240., 1e-3, 0., 1. ]"),
            path +
                ": camera_matrix: not a camera matrix: element (2, 0) is 0.001, expected 0 "
                "([fx, 0, cx; 0, fy, cy; 0, 0, 1])");
  EXPECT_EQ(with("image_width: 640", "image_width: 960.5"),
            path + ": image_width: expected an integer (pixels), got number 960.5");
  EXPECT_EQ(with("image_width: 640", "image_width: \"abc\""),
            path + ": image_width: expected an integer (pixels), got string \"abc\"");
  EXPECT_EQ(with("image_height: 480", "image_height: [ 480 ]"),
            path + ": image_height: expected an integer (pixels), got a list");
  EXPECT_EQ(with("image_width: 640\n", ""), path + ": image_width: missing required key");
  EXPECT_EQ(with("image_height: 480\n", "image_height: 480\nimage_width: 800\n"),
            path +
                ": line 5: the key 'image_width' again (first on line 3): each key is given "
                "once");
  EXPECT_EQ(with("   dt: d\n   data: [ 500.", "   dt: d\n   rows: 3\n   data: [ 500."),
            path + ": line 9: the key 'rows' again (first on line 6): each key is given once");
  // XML: the same size rules.
  const std::string xml = TempPath("strict.xml");
  WriteText(xml,
            "<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_width>960.5</image_width>\n"
            "<image_height>480</image_height>\n</opencv_storage>\n");
  EXPECT_EQ(ErrorOf(xml), xml + ": image_width: expected an integer (pixels), got number 960.5");
  std::filesystem::remove(xml);
  std::filesystem::remove(path);
}

// The same key in two mappings, and the items of a list, are not keys given twice.
TEST(CameraIo, KeysOfOtherMappingsAreNotDuplicates) {
  const std::string path = TempPath("lists.yml");
  std::string text = kCalibration;
  text += "x-views:\n  - rows: 1\n    cols: 2\n  - rows: 3\n    cols: 4\n";
  WriteText(path, text);
  EXPECT_EQ(ReadOpenCvIntrinsics(path).width, 640);
  std::filesystem::remove(path);
}

// OpenCV's own errors become InputErrors naming the file.
TEST(CameraIo, OpenCvErrorsNameTheFile) {
  const std::string path = TempPath("short.yml");
  std::string text = kCalibration;
  text.replace(text.find("0., 0., 1. ]"), 12, "0. ]");
  WriteText(path, text);
  const std::string message = ErrorOf(path);
  EXPECT_EQ(message.rfind(path + ": not an OpenCV calibration file: ", 0), 0u) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  std::filesystem::remove(path);
  EXPECT_NE(ErrorOf("/nonexistent/file.yml").find("No such file"), std::string::npos);
}

}  // namespace
}  // namespace groundcal
