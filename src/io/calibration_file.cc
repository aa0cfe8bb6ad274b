// calibration.yaml (calibration_file.h), written with cv::FileStorage into memory.
#include "groundcal/calibration_file.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "groundcal/circular.h"
#include "groundcal/error.h"
#include "groundcal/export.h"

namespace groundcal {

Calibration CalibrationFromResult(const Dataset& dataset, const Result& refined,
                                  const CameraIntrinsics& camera) {
  Calibration c;
  c.model = refined.mount ? "mount" : "per_frame";
  std::vector<GroundPose> poses;
  double squares = 0.0;
  int with_rms = 0;
  for (const FrameResult& f : refined.frames) {
    if (!f.ok) {
      c.refused.emplace_back(f.id, f.error);
      continue;
    }
    c.used.push_back(f.id);
    poses.push_back(f.pose);
    if (f.rms_px) {
      squares += *f.rms_px * *f.rms_px;
      ++with_rms;
    }
  }
  for (const Frame& f : dataset.frames) {
    if (f.rejected) c.refused.emplace_back(f.id, *f.rejected);
  }
  if (with_rms > 0) c.rms_px = std::sqrt(squares / with_rms);
  if (refined.mount) {
    c.pose = *refined.mount;
    c.sigma = refined.mount_sigma;
    c.pose_from = "mount";
    c.unobservable = refined.mount_unobservable;
  } else {
    auto [median, sigma] = MedianPose(poses);
    // With few frames their spread says little (one frame: none): the sigma is at least the
    // frames' own median sigma over sqrt(frames).
    std::vector<GroundPose> sigmas;
    for (const FrameResult& f : refined.frames)
      if (f.ok && f.sigma) sigmas.push_back(*f.sigma);
    if (!sigmas.empty()) {
      const GroundPose typical = MedianPose(sigmas).first;
      const double root = std::sqrt(static_cast<double>(poses.size()));
      for (const PoseParameter p : kAllPoseParameters)
        Get(sigma, p) = std::max(Get(sigma, p), Get(typical, p) / root);
    }
    c.pose = median;
    c.sigma = sigma;
    c.pose_from = "median of " + std::to_string(poses.size()) + " per-frame poses";
  }
  c.camera_x = dataset.camera_x;
  c.camera = camera;
  if (refined.intrinsics) {
    c.camera.fx = refined.intrinsics->fx;
    c.camera.fy = refined.intrinsics->fy;
    c.camera.cx = refined.intrinsics->cx;
    c.camera.cy = refined.intrinsics->cy;
  }
  c.frames = static_cast<int>(dataset.frames.size());
  return c;
}

std::optional<double> SigmaOf(const Calibration& c, PoseParameter parameter) {
  if (!c.sigma) return std::nullopt;
  const std::string name = PoseParameterName(parameter);
  if (std::find(c.unobservable.begin(), c.unobservable.end(), name) != c.unobservable.end())
    return std::nullopt;
  const double sigma = Get(*c.sigma, parameter);
  if (std::isnan(sigma)) return std::nullopt;
  return sigma;
}

std::string HeldAtSeedSentence(const std::vector<std::string>& unobservable) {
  if (unobservable.empty()) return "";
  const bool one = unobservable.size() == 1;
  const std::string how = HowToObserve(unobservable);
  return NamesInWords(unobservable) + (one ? " is" : " are") +
         " not observed: nothing in these frames tells " + (one ? "it" : "them") +
         " apart from the vehicle's own motion, so " + (one ? "it is" : "they are") + " held at " +
         (one ? "its seed" : "their seed") + " (the frames' mean closed-form value) and " +
         (one ? "has" : "have") + " no sigma" +
         (how.empty() ? "" : "; to estimate " + std::string(one ? "it" : "them") + ", " + how) +
         ".";
}

int DecimalsFor(std::optional<double> sigma, int at_least) {
  if (sigma && *sigma > 0.0 && std::isfinite(*sigma))
    return std::max(at_least, 1 - static_cast<int>(std::floor(std::log10(*sigma))));
  return at_least;
}

std::string CalibrationYaml(const Calibration& c) {
  cv::FileStorage fs(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "format"
     << "groundcal-calibration";
  fs << "version" << 1;
  fs << "groundcal_version" << c.version;
  fs << "command_line" << c.command_line;
  fs << "model" << c.model;
  fs << "pose_from" << c.pose_from;
  // The self-check (model_check.h, CheckModel): model_fits 1 or 0, and when 0 the sentence.
  if (!c.model_choice.empty()) fs << "model_choice" << c.model_choice;
  if (c.checked) {
    fs << "model_fits" << (c.problem.empty() ? 1 : 0);
    if (!c.problem.empty()) fs << "model_problem" << c.problem;
    if (c.per_frame_rms_px) fs << "per_frame_rms_px" << *c.per_frame_rms_px;
  }
  // Angles in degrees, lengths in metres (dataset-format.md, "Result").
  fs << "pose"
     << "{";
  for (const PoseParameter p : kAllPoseParameters) fs << PoseParameterName(p) << Get(c.pose, p);
  fs << "x" << c.pose.x.value_or(c.camera_x);
  fs << "}";
  if (c.sigma) {
    // A number held at its seed is not observed: its sigma is NaN (.Nan, which cv::FileStorage
    // reads as NaN), never 0.
    fs << "sigma"
       << "{";
    for (const PoseParameter p : kAllPoseParameters) {
      const std::optional<double> sigma = SigmaOf(c, p);
      fs << PoseParameterName(p) << sigma.value_or(std::numeric_limits<double>::quiet_NaN());
    }
    if (c.pose.x && c.sigma->x) fs << "x" << *c.sigma->x;
    fs << "}";
  }
  if (!c.unobservable.empty()) fs.writeComment(HeldAtSeedSentence(c.unobservable));
  fs << "unobservable"
     << "[";
  for (const std::string& name : c.unobservable) fs << name;
  fs << "]";
  // The same as a transform: p_ground = R p_camera + t (camera: x right, y down, z along the
  // optical axis; ground: X forward, Y left, Z up).
  const GroundFromCamera g = GroundFromCamera::FromPose(c.pose, c.camera_x);
  const Eigen::Matrix4d ground_from_camera = GroundFromCameraMatrix(g);
  cv::Mat m(4, 4, CV_64F);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) m.at<double>(i, j) = ground_from_camera(i, j);
  }
  fs << "ground_from_camera" << m;
  const Eigen::Quaterniond q = RotationQuaternion(g.rotation);  // w >= 0
  fs << "rotation_quaternion_wxyz"
     << "[" << q.w() << q.x() << q.y() << q.z() << "]";
  fs << "translation"
     << "[" << g.translation.x() << g.translation.y() << g.translation.z() << "]";
  // The intrinsics, as OpenCV's calibration files give them.
  fs << "image_width" << c.camera.width;
  fs << "image_height" << c.camera.height;
  cv::Mat k = (cv::Mat_<double>(3, 3) << c.camera.fx, 0.0, c.camera.cx, 0.0, c.camera.fy,
               c.camera.cy, 0.0, 0.0, 1.0);
  fs << "camera_matrix" << k;
  cv::Mat d(1, static_cast<int>(c.camera.distortion.size()), CV_64F);
  for (std::size_t i = 0; i < c.camera.distortion.size(); ++i) {
    d.at<double>(0, static_cast<int>(i)) = c.camera.distortion[i];
  }
  fs << "distortion_coefficients" << d;
  if (c.rms_px) fs << "rms_px" << *c.rms_px;
  fs << "frames" << c.frames;
  fs << "frames_used" << static_cast<int>(c.used.size());
  fs << "frames_refused" << static_cast<int>(c.refused.size());
  fs << "used"
     << "[";
  for (const std::string& id : c.used) fs << id;
  fs << "]";
  fs << "refused"
     << "[";
  for (const auto& [id, reason] : c.refused)
    fs << "{"
       << "id" << id << "reason" << reason << "}";
  fs << "]";
  return fs.releaseAndGetString();
}

std::pair<GroundPose, GroundPose> MedianPose(const std::vector<GroundPose>& poses) {
  if (poses.empty()) throw InputError("no pose to take the median of");
  GroundPose median, sigma;
  const auto median_of = [](std::vector<double> v) {
    const std::size_t h = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + h, v.end());
    double m = v[h];
    if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + h));
    return m;
  };
  for (const PoseParameter k : kAllPoseParameters) {
    std::vector<double> values;
    for (const GroundPose& p : poses) values.push_back(Get(p, k));
    // Angles on the circle: unwrapped about their circular mean (a roll of 179 and one of -179
    // are 2 deg apart, not 358), the median wrapped back to [-180, 180].
    if (IsAngle(k)) values = UnwrappedAboutDeg(std::move(values), CircularMeanDeg(values));
    const double m = median_of(values);
    for (double& v : values) v = std::abs(v - m);
    Get(median, k) = IsAngle(k) ? WrappedDeg(m) : m;
    Get(sigma, k) = 1.4826 * median_of(values) / std::sqrt(static_cast<double>(poses.size()));
  }
  return {median, sigma};
}

}  // namespace groundcal
