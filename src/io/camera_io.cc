// Camera files: OpenCV's calibration YAML/XML/JSON through cv::FileStorage.
//
// OpenCV's parsers bound neither the input nor the nesting: they read /dev/zero or a FIFO until
// memory runs out, and recurse once per nesting level, so that 25 000 nested XML elements or
// 50 000 nested YAML brackets overflow the stack (a segmentation fault). The file is therefore
// read here, with limits, and handed to cv::FileStorage from memory:
//   - at most kMaxCameraFileBytes (1 MiB; OpenCV's calibration sample writes 3 kB, with the
//     extrinsics of every view), a regular file refused before it is read, a FIFO while;
//   - text: a NUL byte (/dev/zero, a binary file) is refused where it is;
//   - brackets ([ {) and XML elements nested at most kMaxCameraFileDepth (64) deep, counted
//     everywhere in the text (also in strings: a bound, never less than what OpenCV nests);
//     YAML's nesting by indentation is bounded by the file size (about 1 400 levels in 1 MiB,
//     which OpenCV parses on an 8 MB stack).
// Matrices are read after checking the size they declare (OpenCV allocates it first), and every
// cv::Exception becomes an InputError naming the file.
#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>

#include "camera_json.h"
#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "json_reader.h"

namespace groundcal {
namespace {

constexpr std::uintmax_t kMaxCameraFileBytes = 1 << 20;
constexpr int kMaxCameraFileDepth = 64;

std::string TooLong(const std::string& path) {
  return path + ": the camera file is longer than " + std::to_string(kMaxCameraFileBytes) +
         " bytes (1 MiB, the limit for a camera file)";
}

// The whole file, within the limits on size and content above.
std::string ReadCameraFile(const std::string& path) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (std::filesystem::is_directory(status)) {
    throw InputError(path + ": cannot read a camera file: this is a directory");
  }
  if (std::filesystem::is_regular_file(status)) {
    const std::uintmax_t size = std::filesystem::file_size(path, error);
    if (!error && size > kMaxCameraFileBytes) {
      throw InputError(TooLong(path) + "; the file has " + std::to_string(size) + " bytes");
    }
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the camera file: " + std::strerror(errno));
  std::string text;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof(buffer)) || in.gcount() > 0) {
    const std::size_t n = static_cast<std::size_t>(in.gcount());
    if (const void* nul = std::memchr(buffer, '\0', n)) {
      const std::size_t offset = text.size() + (static_cast<const char*>(nul) - buffer);
      throw InputError(path + ": not a camera file: a NUL byte (0x00) at byte " +
                       std::to_string(offset) + " (OpenCV calibration files are text)");
    }
    if (text.size() + n > kMaxCameraFileBytes) throw InputError(TooLong(path));
    text.append(buffer, n);
  }
  if (in.bad()) throw InputError(path + ": cannot read the camera file");
  return text;
}

// Refuses brackets and XML elements nested deeper than kMaxCameraFileDepth. Counts '[' and '{'
// and XML start tags ('<' not followed by '/', '?' or '!') as opening, ']', '}', end tags and
// "/>" as closing, wherever they are.
void CheckNesting(const std::string& path, const std::string& text) {
  int depth = 0;
  int line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const char next = i + 1 < text.size() ? text[i + 1] : '\0';
    if (c == '\n') ++line;
    if (c == '[' || c == '{' || (c == '<' && next != '/' && next != '?' && next != '!')) {
      if (++depth > kMaxCameraFileDepth) {
        throw InputError(path + ": line " + std::to_string(line) + ": nested deeper than " +
                         std::to_string(kMaxCameraFileDepth) +
                         " levels (the limit for a camera file; OpenCV's calibration files "
                         "nest 3)");
      }
    } else if (c == ']' || c == '}' || (c == '<' && next == '/') || (c == '/' && next == '>')) {
      depth = std::max(0, depth - 1);
    }
  }
}

// Reads the matrix at `node` after checking its declared size: OpenCV allocates rows x cols (or
// the `sizes` of an n-dimensional matrix) before it counts the data, so that `rows: 100000,
// cols: 100000` with one number asked for 80 GB.
void ReadMatrix(const std::string& path, const cv::FileStorage& fs, const std::string& name,
                std::int64_t max_elements, cv::Mat& m) {
  const cv::FileNode node = fs[name];
  if (node.isMap()) {
    std::int64_t elements = 1;
    bool declared = false;
    // A size that is not an integer is refused too: OpenCV reads a string as INT_MAX and rounds
    // a real (`cols: x` allocated 16 GiB for a 300-byte file, fuzz finding F2).
    const auto multiply = [&](const cv::FileNode& size, const std::string& key) {
      if (size.isNone()) return;
      if (!size.isInt()) {
        throw InputError(path + ": " + name + "." + key + ": expected an integer matrix size");
      }
      declared = true;
      const std::int64_t n = static_cast<int>(size);
      elements = n < 0 || elements > max_elements ? max_elements + 1 : elements * n;
    };
    const cv::FileNode sizes = node["sizes"];
    if (sizes.isSeq()) {
      for (const cv::FileNode& size : sizes) multiply(size, "sizes");
    } else {
      multiply(node["rows"], "rows");
      multiply(node["cols"], "cols");
    }
    if (declared && elements > max_elements) {
      throw InputError(path + ": " + name + ": the matrix declares more than " +
                       std::to_string(max_elements) + " elements");
    }
  }
  node >> m;
}

// OpenCV's message without its trailing newline, and at most a few hundred bytes of it.
std::string OpenCvMessage(const cv::Exception& e) {
  std::string text = e.msg;
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  constexpr std::size_t kMaxBytes = 300;
  if (text.size() > kMaxBytes) text = text.substr(0, kMaxBytes) + "...";
  return text;
}

}  // namespace

namespace internal {

CameraIntrinsics ReadCameraJson(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  CameraIntrinsics camera;
  camera.width = object.Required("width").AsInt();
  camera.height = object.Required("height").AsInt();
  camera.fx = object.Required("fx").AsNumber();
  camera.fy = object.Required("fy").AsNumber();
  camera.cx = object.Required("cx").AsNumber();
  camera.cy = object.Required("cy").AsNumber();
  if (const auto distortion = object.Optional("distortion")) {
    camera.distortion = distortion->AsNumbers();
  }
  object.Finish();
  return camera;
}

}  // namespace internal

CameraIntrinsics ReadOpenCvIntrinsics(const std::string& path) {
  const std::string text = ReadCameraFile(path);
  CheckNesting(path, text);
  CameraIntrinsics camera;
  cv::Mat k, dist;
  try {
    cv::FileStorage fs;
    if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY)) {
      throw InputError(path + ": cannot open as an OpenCV calibration file");
    }
    ReadMatrix(path, fs, "camera_matrix", 9, k);
    ReadMatrix(path, fs, "distortion_coefficients", 14, dist);
    fs["image_width"] >> camera.width;
    fs["image_height"] >> camera.height;
    if (k.rows != 3 || k.cols != 3 || k.channels() != 1) {
      throw InputError(path + ": camera_matrix: missing or not 3x3 (of one channel)");
    }
    k.convertTo(k, CV_64F);
    if (!dist.empty()) {
      dist.convertTo(dist, CV_64F);
      dist = dist.reshape(1, 1);
    }
  } catch (const cv::Exception& e) {
    throw InputError(path + ": not an OpenCV calibration file: " + OpenCvMessage(e));
  }
  camera.fx = k.at<double>(0, 0);
  camera.fy = k.at<double>(1, 1);
  camera.cx = k.at<double>(0, 2);
  camera.cy = k.at<double>(1, 2);
  if (k.at<double>(0, 1) != 0.0) {
    throw InputError(path + ": camera_matrix: a skewed camera matrix is not supported");
  }
  if (!dist.empty()) camera.distortion.assign(dist.begin<double>(), dist.end<double>());
  try {
    camera.Check();
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  return camera;
}

}  // namespace groundcal
