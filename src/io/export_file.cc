// The files of `groundcal export` (export_file.h): ROS YAML, URDF and camera_info written as
// text, OpenCV's YAML through cv::FileStorage, JSON through the project's JSON writer.
#include "groundcal/export_file.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "../core/check_util.h"
#include "groundcal/enum_names.h"
#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "json_reader.h"

namespace groundcal {
namespace {

constexpr EnumName<ExportFormat> kExportFormatNames[] = {
    {ExportFormat::kRos, "ros"},
    {ExportFormat::kUrdf, "urdf"},
    {ExportFormat::kOpenCv, "opencv"},
    {ExportFormat::kJson, "json"},
    {ExportFormat::kCameraInfo, "camera_info"}};

constexpr const char* kExportFormat = "groundcal-export";
constexpr int kExportVersion = 1;

// A finite number in the shortest form that reads back to the same double. YAML 1.1 (PyYAML,
// ROS 1's rosparam) takes an exponent for a float only after a point: "1e-05" would be a string
// there, "1.0e-05" is a float.
std::string Number(double value, const std::string& what) {
  if (!std::isfinite(value)) throw Error("cannot write " + what + ": not a finite number");
  std::string text = internal::FormatDouble(value);
  const std::size_t e = text.find('e');
  if (e != std::string::npos && text.find('.') == std::string::npos) text.insert(e, ".0");
  return text;
}

// A YAML (and JSON) double-quoted string.
std::string YamlString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      char escaped[8];
      std::snprintf(escaped, sizeof(escaped), "\\x%02x", u);
      out += escaped;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// A name (CheckFrameName's characters) as a YAML scalar: plain, as ROS writes names, unless YAML
// 1.1 would read it as something else than a string (a number, true, no, null, ...).
std::string YamlName(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](char c) {
    return static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  });
  static const char* const kSpecial[] = {"y",  "n",   "yes",  "no",  "true", "false",
                                         "on", "off", "null", "nan", ".nan", ".inf"};
  const bool special = std::any_of(std::begin(kSpecial), std::end(kSpecial),
                                   [&](const char* word) { return lower == word; });
  const bool starts_like_number =
      !name.empty() &&
      (std::isdigit(static_cast<unsigned char>(name[0])) || name[0] == '.' || name[0] == '-');
  return special || starts_like_number ? YamlString(name) : name;
}

// `text` on one line, for a comment: control characters as spaces.
std::string OneLine(std::string text) {
  for (char& c : text) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  }
  return text;
}

// `text` in an XML comment, where "--" may not appear.
std::string XmlCommentText(const std::string& text) {
  std::string out = OneLine(text);
  for (std::size_t at = out.find("--"); at != std::string::npos; at = out.find("--", at)) {
    out.replace(at, 2, "- -");
  }
  return out;
}

// "yaw: 1.0, pitch: -10.0, ..." of the pose numbers that `keep` keeps, with `x` where given.
template <typename Keep>
std::string PoseFlow(const GroundPose& pose, std::optional<double> x, const Keep& keep,
                     const std::string& what) {
  std::string text;
  for (const PoseParameter p : kAllPoseParameters) {
    if (!keep(p)) continue;
    text += (text.empty() ? "" : ", ") + std::string(PoseParameterName(p)) + ": " +
            Number(Get(pose, p), what);
  }
  if (x) text += (text.empty() ? "x: " : ", x: ") + Number(*x, what);
  return text;
}

bool IsUnobservable(const ExportedPose& e, PoseParameter p) {
  return std::find(e.unobservable.begin(), e.unobservable.end(), PoseParameterName(p)) !=
         e.unobservable.end();
}

// The pose numbers, with x the centre's X that the transform uses.
std::string PoseText(const ExportedPose& e) {
  return PoseFlow(
      e.pose, e.ground_from_camera.translation.x(), [](PoseParameter) { return true; }, "pose");
}

// Sigma of the five numbers (x's where the pose has its own x), `held` for those held at their
// seed (not observed: no sigma); "" without a sigma.
std::string SigmaText(const ExportedPose& e, const std::string& held) {
  if (!e.sigma) return "";
  std::string text;
  for (const PoseParameter p : kAllPoseParameters) {
    text += (text.empty() ? "" : ", ") + std::string(PoseParameterName(p)) + ": " +
            (IsUnobservable(e, p) ? held : Number(Get(*e.sigma, p), "sigma"));
  }
  if (e.pose.x && e.sigma->x) text += ", x: " + Number(*e.sigma->x, "sigma");
  return text;
}

std::string Vector3Text(const Eigen::Vector3d& v, const char* separator, const std::string& what) {
  return Number(v.x(), what) + separator + Number(v.y(), what) + separator + Number(v.z(), what);
}

cv::Mat ToCvMat(const Eigen::Matrix4d& m) {
  cv::Mat out(4, 4, CV_64F);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) out.at<double>(i, j) = m(i, j);
  }
  return out;
}

internal::Json MatrixJson(const Eigen::Matrix4d& m, const std::string& what) {
  internal::Json rows = internal::Json::array();
  for (int i = 0; i < 4; ++i) {
    internal::Json row = internal::Json::array();
    for (int j = 0; j < 4; ++j) {
      if (!std::isfinite(m(i, j))) throw Error("cannot write " + what + ": not a finite number");
      row.push_back(m(i, j));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

void WritePoseNode(cv::FileStorage& fs, const char* name, const GroundPose& pose,
                   std::optional<double> x, const ExportedPose& e, bool sigma) {
  fs << name << "{";
  for (const PoseParameter p : kAllPoseParameters) {
    // A number held at its seed has no sigma: NaN (.Nan, which cv::FileStorage reads back).
    const bool held = sigma && IsUnobservable(e, p);
    fs << PoseParameterName(p) << (held ? std::numeric_limits<double>::quiet_NaN() : Get(pose, p));
  }
  if (x) fs << "x" << *x;
  fs << "}";
}

}  // namespace

const char* ExportFormatName(ExportFormat format) { return NameOf(kExportFormatNames, format); }

ExportFormat ParseExportFormat(const std::string& name) {
  return ParseName(kExportFormatNames, name, "format");
}

bool ExportsPose(ExportFormat format) { return format != ExportFormat::kCameraInfo; }

bool UsesRobotFrames(ExportFormat format) {
  return format == ExportFormat::kRos || format == ExportFormat::kUrdf;
}

std::string StaticTransformPublisherCommand(const GroundFromCamera& parent_from_camera,
                                            const RobotFrames& frames) {
  frames.Check();
  const Eigen::Vector3d& t = parent_from_camera.translation;
  const Eigen::Quaterniond q = RotationQuaternion(parent_from_camera.rotation);
  const std::string what = "the static transform";
  return "ros2 run tf2_ros static_transform_publisher --x " + Number(t.x(), what) + " --y " +
         Number(t.y(), what) + " --z " + Number(t.z(), what) + " --qx " + Number(q.x(), what) +
         " --qy " + Number(q.y(), what) + " --qz " + Number(q.z(), what) + " --qw " +
         Number(q.w(), what) + " --frame-id " + frames.parent + " --child-frame-id " +
         frames.camera;
}

std::string RosTransformYaml(const ExportedPose& e, const RobotFrames& frames) {
  frames.Check();
  const GroundFromCamera g = frames.ParentFromCamera(e.ground_from_camera);
  const Eigen::Quaterniond q = RotationQuaternion(g.rotation);
  const std::string what = "the ROS transform";
  const std::string command = StaticTransformPublisherCommand(g, frames);
  std::ostringstream out;
  out << "# groundcal export: " << frames.parent << " -> " << frames.camera << ", the "
      << OneLine(e.of) << " of " << OneLine(e.result) << "\n"
      << "# REP 103: " << frames.parent << " x forward, y left, z up (groundcal's ground frame, "
      << "its origin moved to base_link); " << frames.camera
      << " z forward, x right, y down (groundcal's camera frame).\n"
      << "# geometry_msgs/TransformStamped: the camera's pose in " << frames.parent << ".\n"
      << "# " << command << "\n"
      << "header:\n"
      << "  frame_id: " << YamlName(frames.parent) << "\n"
      << "child_frame_id: " << YamlName(frames.camera) << "\n"
      << "transform:\n"
      << "  translation:\n"
      << "    x: " << Number(g.translation.x(), what) << "\n"
      << "    y: " << Number(g.translation.y(), what) << "\n"
      << "    z: " << Number(g.translation.z(), what) << "\n"
      << "  rotation:\n"
      << "    x: " << Number(q.x(), what) << "\n"
      << "    y: " << Number(q.y(), what) << "\n"
      << "    z: " << Number(q.z(), what) << "\n"
      << "    w: " << Number(q.w(), what) << "\n"
      << "static_transform_publisher: " << YamlString(command) << "\n"
      << "groundcal:\n"
      << "  format: " << kExportFormat << "\n"
      << "  version: " << kExportVersion << "\n"
      << "  result: " << YamlString(e.result) << "\n"
      << "  pose_of: " << YamlString(e.of) << "\n"
      << "  base_link_in_ground: [" << Vector3Text(frames.base_link_in_ground, ", ", what) << "]\n"
      << "  # the camera in groundcal's ground frame: deg, m\n"
      << "  pose: {" << PoseText(e) << "}\n";
  if (e.sigma) out << "  sigma: {" << SigmaText(e, ".nan") << "}\n";
  out << "  unobservable: [";
  for (std::size_t k = 0; k < e.unobservable.size(); ++k) {
    out << (k ? ", " : "") << e.unobservable[k];
  }
  out << "]\n";
  return out.str();
}

std::string UrdfJointXml(const ExportedPose& e, const RobotFrames& frames) {
  frames.Check();
  const GroundFromCamera g = frames.ParentFromCamera(e.ground_from_camera);
  const Eigen::Vector3d rpy = UrdfRpy(g.rotation);
  const std::string what = "the URDF joint";
  std::ostringstream out;
  out << "<?xml version=\"1.0\"?>\n"
      << "<!-- groundcal export: " << frames.parent << " -> " << frames.camera << ", the "
      << XmlCommentText(e.of) << " of " << XmlCommentText(e.result) << ".\n"
      << "     origin: the camera's optical frame (z forward, x right, y down) in " << frames.parent
      << " (x forward, y left, z up),\n"
      << "     rpy fixed-axis roll about x, pitch about y, yaw about z (radians).\n"
      << "     groundcal pose (deg, m): " << PoseText(e) << "\n";
  if (e.sigma) out << "     sigma (deg, m): " << SigmaText(e, "not observed") << "\n";
  if (!e.unobservable.empty()) {
    out << "     unobservable (held at their seed):";
    for (const std::string& name : e.unobservable) out << " " << name;
    out << "\n";
  }
  out << "     base_link in the ground frame (m): "
      << Vector3Text(frames.base_link_in_ground, ", ", what) << " -->\n"
      << "<robot name=\"groundcal_camera\">\n"
      << "  <link name=\"" << frames.parent << "\"/>\n"
      << "  <link name=\"" << frames.camera << "\"/>\n"
      << "  <joint name=\"" << frames.camera << "_joint\" type=\"fixed\">\n"
      << "    <parent link=\"" << frames.parent << "\"/>\n"
      << "    <child link=\"" << frames.camera << "\"/>\n"
      << "    <origin xyz=\"" << Vector3Text(g.translation, " ", what) << "\" rpy=\""
      << Vector3Text(rpy, " ", what) << "\"/>\n"
      << "  </joint>\n"
      << "</robot>\n";
  return out.str();
}

std::string OpenCvExportYaml(const ExportedPose& e) {
  const GroundFromCamera& g = e.ground_from_camera;
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(g.translation[i]) || !g.rotation.row(i).allFinite()) {
      throw Error("cannot write the OpenCV export: not a finite number");
    }
  }
  const OpenCvExtrinsics cv_pose = ToOpenCv(g);
  cv::FileStorage fs(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "format" << kExportFormat;
  fs << "version" << kExportVersion;
  fs << "result" << e.result;
  fs << "pose_of" << e.of;
  // The camera in the ground frame (X forward, Y left, Z up): deg, m.
  WritePoseNode(fs, "pose", e.pose, g.translation.x(), e, false);
  if (e.sigma) {
    WritePoseNode(fs, "sigma", *e.sigma,
                  e.pose.x && e.sigma->x ? e.sigma->x : std::optional<double>(), e, true);
  }
  fs << "unobservable"
     << "[";
  for (const std::string& name : e.unobservable) fs << name;
  fs << "]";
  // camera_from_ground as cv::solvePnP returns it: p_c = R(rvec) p_g + tvec.
  fs << "rvec" << cv::Mat(cv::Vec3d(cv_pose.rvec.x(), cv_pose.rvec.y(), cv_pose.rvec.z()));
  fs << "tvec" << cv::Mat(cv::Vec3d(cv_pose.tvec.x(), cv_pose.tvec.y(), cv_pose.tvec.z()));
  // p_g = M p_c, and its inverse.
  fs << "ground_from_camera" << ToCvMat(GroundFromCameraMatrix(g));
  fs << "camera_from_ground" << ToCvMat(CameraFromGroundMatrix(g));
  return fs.releaseAndGetString();
}

std::string ExportJson(const ExportedPose& e) {
  using internal::Json;
  Json root = Json::object();
  root["format"] = kExportFormat;
  root["version"] = kExportVersion;
  root["result"] = e.result;
  root["pose_of"] = e.of;
  GroundPose pose = e.pose;
  pose.x = e.ground_from_camera.translation.x();
  root["pose"] = internal::GroundPoseToJson(pose, "pose");
  if (e.sigma) {
    GroundPose sigma = *e.sigma;
    if (!e.pose.x) sigma.x.reset();
    for (const PoseParameter p : kAllPoseParameters) {
      if (IsUnobservable(e, p)) Get(sigma, p) = 0.0;  // written as null
    }
    Json s = internal::GroundPoseToJson(sigma, "sigma");
    for (const std::string& name : e.unobservable) s[name] = nullptr;  // not observed
    root["sigma"] = std::move(s);
  }
  root["unobservable"] = e.unobservable;
  root["ground_from_camera"] =
      MatrixJson(GroundFromCameraMatrix(e.ground_from_camera), "ground_from_camera");
  root["camera_from_ground"] =
      MatrixJson(CameraFromGroundMatrix(e.ground_from_camera), "camera_from_ground");
  std::ostringstream out;
  internal::WriteJson(root, out);
  return out.str();
}

std::string ExportPoseText(ExportFormat format, const ExportedPose& pose,
                           const RobotFrames& frames) {
  switch (format) {
    case ExportFormat::kRos:
      return RosTransformYaml(pose, frames);
    case ExportFormat::kUrdf:
      return UrdfJointXml(pose, frames);
    case ExportFormat::kOpenCv:
      return OpenCvExportYaml(pose);
    case ExportFormat::kJson:
      return ExportJson(pose);
    case ExportFormat::kCameraInfo:
      break;
  }
  throw InputError(std::string("format: ") + ExportFormatName(format) +
                   " is the camera's intrinsics, not a pose (CameraInfoYaml)");
}

std::string CameraInfoYaml(const CameraIntrinsics& camera, const std::string& camera_name) {
  CheckFrameName(camera_name, "camera name");
  // ROS's models of OpenCV's pinhole distortion: plumb_bob (k1, k2, p1, p2, k3) and
  // rational_polynomial (k1, k2, p1, p2, k3, k4, k5, k6).
  std::vector<double> d = camera.distortion;
  if (d.size() > 8) {
    if (std::any_of(d.begin() + 8, d.end(), [](double v) { return v != 0.0; })) {
      throw InputError("camera_info: the camera has " + std::to_string(d.size()) +
                       " distortion coefficients with non-zero thin-prism (s1..s4) or tilt "
                       "(tau_x, tau_y) ones: ROS's plumb_bob (5) and rational_polynomial (8) "
                       "have no place for them");
    }
    d.resize(8);
  }
  const bool rational = d.size() == 8;
  d.resize(rational ? 8 : 5, 0.0);  // none or 4: k3 (and the rest) are 0
  const std::string what = "camera_info";
  const auto list = [&](const std::vector<double>& values) {
    std::string text = "[";
    for (std::size_t k = 0; k < values.size(); ++k) {
      text += (k ? ", " : "") + Number(values[k], what);
    }
    return text + "]";
  };
  const double fx = camera.fx, fy = camera.fy, cx = camera.cx, cy = camera.cy;
  std::ostringstream out;
  out << "image_width: " << camera.width << "\n"
      << "image_height: " << camera.height << "\n"
      << "camera_name: " << YamlName(camera_name) << "\n"
      << "camera_matrix:\n"
      << "  rows: 3\n"
      << "  cols: 3\n"
      << "  data: " << list({fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0}) << "\n"
      << "distortion_model: " << (rational ? "rational_polynomial" : "plumb_bob") << "\n"
      << "distortion_coefficients:\n"
      << "  rows: 1\n"
      << "  cols: " << d.size() << "\n"
      << "  data: " << list(d) << "\n"
      << "rectification_matrix:\n"
      << "  rows: 3\n"
      << "  cols: 3\n"
      << "  data: " << list({1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}) << "\n"
      << "projection_matrix:\n"
      << "  rows: 3\n"
      << "  cols: 4\n"
      << "  data: " << list({fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0}) << "\n";
  return out.str();
}

}  // namespace groundcal
