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
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <utility>

#include "camera_json.h"
#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "json_reader.h"
#include "yaml_shape.h"

namespace groundcal {
namespace {

constexpr std::uintmax_t kMaxCameraFileBytes = 1 << 20;
constexpr int kMaxCameraFileDepth = 64;

std::string TooLong(const std::string& path) {
  return path + ": the camera file is longer than " + std::to_string(kMaxCameraFileBytes) +
         " bytes (1 MiB, the limit for a camera file)";
}

// The whole file, within the limits on size and content above.
std::string ReadCameraText(const std::string& path) {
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

// Opens `text` (within the limits, nesting checked) with cv::FileStorage from memory. YAML must
// have the shape of a camera file first: OpenCV's parser loops forever on some others
// (yaml_shape.h; a ROS file's line numbers then count the header put in front, as OpenCV's do).
// OpenCV's base64 blocks (YAML's `!!binary`, XML's type_id="binary", JSON's "$base64$" strings)
// are refused too: no camera file holds one, and its decoder never returned on a `!!binary` inside
// a matrix's data (found by the camera harness).
cv::FileStorage OpenStorage(const std::string& path, const std::string& text) {
  if (internal::LooksLikeYaml(text)) internal::CheckYamlIsOneMapping(path, text);
  for (const char* marker : {"!!binary", "$base64$", "\"binary\"", "'binary'"}) {
    if (text.find(marker) != std::string::npos) {
      throw InputError(path + ": base64 data (" + marker +
                       ") is not read: a camera file holds its numbers as text");
    }
  }
  cv::FileStorage fs;
  try {
    if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY)) {
      throw InputError(path + ": cannot open as an OpenCV calibration file");
    }
  } catch (const cv::Exception&) {
    throw;  // the callers word OpenCV's own errors
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    // OpenCV's parser can also fail with a standard exception: an empty YAML key inside a
    // mapping (`  : x`) made it build a string of negative length (std::length_error; found by
    // the camera harness).
    throw InputError(path + ": not a valid camera file: OpenCV's parser failed (" + e.what() + ")");
  }
  return fs;
}

// What a node holds, for a message: `number 960.5`, `string "abc"`, `a list`.
std::string DescribeNode(const cv::FileNode& node) {
  if (node.isReal()) {
    char text[40];
    std::snprintf(text, sizeof text, "number %.17g", static_cast<double>(node));
    return text;
  }
  if (node.isString()) {
    std::string value = static_cast<std::string>(node);
    if (value.size() > 60) value = value.substr(0, 60) + "...";
    return "string \"" + value + "\"";
  }
  if (node.isSeq()) return "a list";
  if (node.isMap()) return "a map";
  return "nothing";
}

// The image size key `key` of an OpenCV calibration file: an integer, present (OpenCV reads a
// missing key as 0, a string as 2147483647 and rounds 960.5 to 960).
int ReadImageSide(const std::string& path, const cv::FileStorage& fs, const char* key) {
  const cv::FileNode node = fs[key];
  if (node.isNone()) throw InputError(path + ": " + key + ": missing required key");
  if (!node.isInt()) {
    throw InputError(path + ": " + key + ": expected an integer (pixels), got " +
                     DescribeNode(node));
  }
  return static_cast<int>(node);
}

// CameraIntrinsics::Check, its messages naming the file: "<path>: camera.fy: ...".
void CheckCamera(const std::string& path, const CameraIntrinsics& camera) {
  camera.Check(path, "camera");
}

// OpenCV's calibration file in `text` (YAML with its header, XML or JSON).
CameraIntrinsics ReadOpenCvText(const std::string& path, const std::string& text) {
  CheckNesting(path, text);
  CameraIntrinsics camera;
  cv::Mat k, dist;
  try {
    cv::FileStorage fs = OpenStorage(path, text);
    ReadMatrix(path, fs, "camera_matrix", 9, k);
    ReadMatrix(path, fs, "distortion_coefficients", 14, dist);
    camera.width = ReadImageSide(path, fs, "image_width");
    camera.height = ReadImageSide(path, fs, "image_height");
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
  // The rest of the pinhole matrix's shape, as ROS's reader checks it: [fx 0 cx; 0 fy cy; 0 0 1].
  const std::pair<int, int> fixed[] = {{1, 0}, {2, 0}, {2, 1}, {2, 2}};
  for (const auto& [row, col] : fixed) {
    const double expected = row == 2 && col == 2 ? 1.0 : 0.0;
    if (k.at<double>(row, col) != expected) {
      char text[160];
      std::snprintf(text, sizeof text,
                    ": camera_matrix: not a camera matrix: element (%d, %d) is %.17g, expected %g "
                    "([fx, 0, cx; 0, fy, cy; 0, 0, 1])",
                    row, col, k.at<double>(row, col), expected);
      throw InputError(path + text);
    }
  }
  if (!dist.empty()) camera.distortion.assign(dist.begin<double>(), dist.end<double>());
  CheckCamera(path, camera);
  return camera;
}

// ---- ROS camera_info YAML ----------------------------------------------------------------------

// ROS's distortion models that are OpenCV's pinhole model, and their coefficient counts (in
// OpenCV's order: k1, k2, p1, p2, k3[, k4, k5, k6]).
struct RosModel {
  const char* name;
  std::size_t coefficients;
};
constexpr RosModel kRosModels[] = {{"plumb_bob", 5}, {"rational_polynomial", 8}};

// ROS's camera_info (camera_calibration_parsers' YAML): a `distortion_model`, or a camera
// matrix that is a plain map with `data` (OpenCV's is an !!opencv-matrix with `dt`).
bool IsRosCameraInfo(const cv::FileStorage& fs) {
  if (!fs["distortion_model"].isNone()) return true;
  const cv::FileNode k = fs["camera_matrix"];
  return k.isMap() && !k["data"].isNone() && k["dt"].isNone();
}

[[noreturn]] void FailRos(const std::string& path, const std::string& key,
                          const std::string& what) {
  throw InputError(path + ": " + key + ": " + what + " (ROS camera_info)");
}

int RosInt(const std::string& path, const cv::FileStorage& fs, const std::string& key) {
  const cv::FileNode node = fs[key];
  if (node.isNone()) FailRos(path, key, "missing required key");
  if (!node.isInt()) FailRos(path, key, "expected an integer");
  return static_cast<int>(node);
}

// The `data` of the matrix `key`: `count` numbers (any count when 0), rows x cols of them where
// the matrix gives its size.
std::vector<double> RosMatrix(const std::string& path, const cv::FileStorage& fs,
                              const std::string& key, std::size_t count) {
  const cv::FileNode node = fs[key];
  if (node.isNone()) FailRos(path, key, "missing required key");
  if (!node.isMap()) FailRos(path, key, "expected a map with rows, cols and data");
  const cv::FileNode data = node["data"];
  if (data.isNone()) FailRos(path, key + ".data", "missing required key");
  if (!data.isSeq()) FailRos(path, key + ".data", "expected a list of numbers");
  std::vector<double> numbers;
  numbers.reserve(data.size());
  for (const cv::FileNode& element : data) {
    if (!element.isInt() && !element.isReal()) {
      FailRos(path, key + ".data[" + std::to_string(numbers.size()) + "]", "expected a number");
    }
    numbers.push_back(static_cast<double>(element));
  }
  if (count != 0 && numbers.size() != count) {
    FailRos(
        path, key + ".data",
        "expected " + std::to_string(count) + " numbers, got " + std::to_string(numbers.size()));
  }
  std::int64_t declared = 1;
  bool sized = false;
  for (const char* size_key : {"rows", "cols"}) {
    const cv::FileNode size = node[size_key];
    if (size.isNone()) continue;
    if (!size.isInt()) FailRos(path, key + "." + size_key, "expected an integer matrix size");
    sized = true;
    declared *= std::max(0, static_cast<int>(size));
    declared = std::min<std::int64_t>(declared, std::int64_t{1} << 40);
  }
  if (sized && declared != static_cast<std::int64_t>(numbers.size())) {
    FailRos(path, key,
            "rows x cols is " + std::to_string(declared) + ", but data has " +
                std::to_string(numbers.size()) + " numbers");
  }
  return numbers;
}

CameraIntrinsics ReadRosCameraInfo(const std::string& path, const cv::FileStorage& fs) {
  CameraIntrinsics camera;
  camera.width = RosInt(path, fs, "image_width");
  camera.height = RosInt(path, fs, "image_height");
  const std::vector<double> k = RosMatrix(path, fs, "camera_matrix", 9);
  if (k[1] != 0.0) {
    FailRos(path, "camera_matrix.data[1]", "a skewed camera matrix is not supported");
  }
  if (k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) {
    FailRos(path, "camera_matrix.data",
            "not a camera matrix: expected [fx, 0, cx, 0, fy, cy, 0, 0, 1]");
  }
  camera.fx = k[0];
  camera.cx = k[2];
  camera.fy = k[4];
  camera.cy = k[5];
  const cv::FileNode model_node = fs["distortion_model"];
  if (model_node.isNone()) FailRos(path, "distortion_model", "missing required key");
  if (!model_node.isString()) FailRos(path, "distortion_model", "expected a string");
  const std::string model = static_cast<std::string>(model_node);
  const RosModel* found = nullptr;
  for (const RosModel& known : kRosModels) {
    if (model == known.name) found = &known;
  }
  if (found == nullptr) {
    const std::string shown = model.size() > 60 ? model.substr(0, 60) + "..." : model;
    FailRos(path, "distortion_model",
            "\"" + shown +
                "\" is not supported: groundcal reads plumb_bob (5 coefficients) and "
                "rational_polynomial (8), OpenCV's pinhole model");
  }
  camera.distortion = RosMatrix(path, fs, "distortion_coefficients", 0);
  if (camera.distortion.size() != found->coefficients) {
    FailRos(path, "distortion_coefficients.data",
            std::string(found->name) + " has " + std::to_string(found->coefficients) +
                " coefficients (k1, k2, p1, p2, k3" +
                (found->coefficients == 8 ? ", k4, k5, k6" : "") + "), got " +
                std::to_string(camera.distortion.size()));
  }
  CheckCamera(path, camera);
  return camera;
}

// ---- a dataset's camera object as JSON, or OpenCV's JSON ----------------------------------------

CameraIntrinsics ReadJsonCamera(const std::string& path, const std::string& text) {
  internal::Json document = internal::ParseJson(text, path);
  const internal::ScopedJsonRelease release(document);
  if (document.is_object() && document.contains("camera_matrix")) {
    return ReadOpenCvText(path, text);  // what cv::FileStorage writes as .json
  }
  const internal::JsonCursor root(document, path);
  if (document.is_object() && document.contains("format") && document.contains("camera")) {
    root.Fail(
        "a whole groundcal file; a camera file holds a dataset's camera object alone "
        "({\"width\": ..., \"fx\": ...})");
  }
  const CameraIntrinsics camera = internal::ReadCameraJson(root);
  camera.Check(path, "");
  return camera;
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
  return ReadOpenCvText(path, ReadCameraText(path));
}

CameraIntrinsics ReadCameraFile(const std::string& path) {
  const std::string text = ReadCameraText(path);
  // Nesting is checked first, on the file as it is (the messages give its line numbers).
  CheckNesting(path, text);
  // The first character that is not white space (nor a UTF-8 byte order mark) tells the format.
  const std::size_t bom = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  const std::size_t first = text.find_first_not_of(" \t\r\n", bom);
  if (first == std::string::npos) {
    throw InputError(path + ": not a camera file: the file is empty" +
                     (text.empty() ? std::string() : " (white space only)"));
  }
  const char c = text[first];
  if (c == '{' || c == '[') return ReadJsonCamera(path, text);
  if (c == '<') return ReadOpenCvText(path, text);  // XML
  // YAML, without the byte order mark, which OpenCV's parser refuses. That parser also wants its
  // "%YAML:1.0" header, which ROS's writer leaves out: it is put in front (OpenCV's own messages
  // then count one line more than the file has).
  const std::string body = text.substr(bom);
  const std::string yaml = text.compare(first, 5, "%YAML") == 0 ? body : "%YAML:1.0\n" + body;
  try {
    cv::FileStorage fs = OpenStorage(path, yaml);
    if (IsRosCameraInfo(fs)) return ReadRosCameraInfo(path, fs);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": not a camera file: " + OpenCvMessage(e));
  }
  return ReadOpenCvText(path, yaml);
}

}  // namespace groundcal
