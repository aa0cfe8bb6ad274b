#include "groundcal/camera.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>

#include "groundcal/error.h"

namespace groundcal {
namespace {

bool ValidDistortionCount(size_t n) {
  return n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14;
}

cv::Matx33d CvK(const CameraIntrinsics& camera) {
  return cv::Matx33d(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
}

std::vector<cv::Point2d> ToCv(const std::vector<Eigen::Vector2d>& points) {
  std::vector<cv::Point2d> out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(p.x(), p.y());
  return out;
}

std::vector<Eigen::Vector2d> FromCv(const std::vector<cv::Point2d>& points) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(p.x, p.y);
  return out;
}

}  // namespace

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Matrix3d CameraIntrinsics::KInverse() const {
  Eigen::Matrix3d k;
  k << 1.0 / fx, 0.0, -cx / fx, 0.0, 1.0 / fy, -cy / fy, 0.0, 0.0, 1.0;
  return k;
}

bool CameraIntrinsics::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

void CameraIntrinsics::Check() const {
  auto fail = [](const std::string& what) { throw InputError("camera." + what); };
  if (width <= 0) fail("width: must be a positive number of pixels");
  if (height <= 0) fail("height: must be a positive number of pixels");
  if (!(std::isfinite(fx) && fx > 0.0)) fail("fx: must be a positive finite number");
  if (!(std::isfinite(fy) && fy > 0.0)) fail("fy: must be a positive finite number");
  if (!std::isfinite(cx)) fail("cx: must be finite");
  if (!std::isfinite(cy)) fail("cy: must be finite");
  if (!ValidDistortionCount(distortion.size())) {
    fail("distortion: OpenCV takes 0, 4, 5, 8, 12 or 14 coefficients, not " +
         std::to_string(distortion.size()));
  }
  for (size_t k = 0; k < distortion.size(); ++k) {
    if (!std::isfinite(distortion[k])) fail("distortion[" + std::to_string(k) + "]: not finite");
  }
}

std::vector<Eigen::Vector2d> UndistortPixels(const CameraIntrinsics& camera,
                                             const std::vector<Eigen::Vector2d>& raw) {
  if (raw.empty() || !camera.HasDistortion()) return raw;
  std::vector<cv::Point2d> src = ToCv(raw), dst;
  const cv::Mat dist(camera.distortion, /*copyData=*/true);
  const cv::Matx33d k = CvK(camera);
  // OpenCV's fixed-point iteration, run until it stops moving rather than its default 5 steps.
  cv::undistortPoints(
      src, dst, k, dist, cv::noArray(), k,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
  return FromCv(dst);
}

Eigen::Vector2d UndistortPixel(const CameraIntrinsics& camera, const Eigen::Vector2d& raw) {
  return UndistortPixels(camera, {raw}).front();
}

std::vector<Eigen::Vector2d> DistortPixels(const CameraIntrinsics& camera,
                                           const std::vector<Eigen::Vector2d>& ideal) {
  if (ideal.empty() || !camera.HasDistortion()) return ideal;
  std::vector<cv::Point3d> rays;
  rays.reserve(ideal.size());
  for (const auto& p : ideal) {
    rays.emplace_back((p.x() - camera.cx) / camera.fx, (p.y() - camera.cy) / camera.fy, 1.0);
  }
  std::vector<cv::Point2d> out;
  const cv::Mat dist(camera.distortion, /*copyData=*/true);
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CvK(camera), dist, out);
  return FromCv(out);
}

Eigen::Vector2d DistortPixel(const CameraIntrinsics& camera, const Eigen::Vector2d& ideal) {
  return DistortPixels(camera, {ideal}).front();
}

CameraIntrinsics ReadOpenCvIntrinsics(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) {
      throw InputError(path + ": cannot open as an OpenCV calibration file");
    }
  } catch (const cv::Exception& e) {
    throw InputError(path + ": not an OpenCV calibration file: " + e.msg);
  }
  CameraIntrinsics camera;
  cv::Mat k, dist;
  try {
    fs["camera_matrix"] >> k;
    fs["distortion_coefficients"] >> dist;
    fs["image_width"] >> camera.width;
    fs["image_height"] >> camera.height;
  } catch (const cv::Exception& e) {
    throw InputError(path + ": " + e.msg);
  }
  if (k.rows != 3 || k.cols != 3) throw InputError(path + ": camera_matrix: missing or not 3x3");
  k.convertTo(k, CV_64F);
  camera.fx = k.at<double>(0, 0);
  camera.fy = k.at<double>(1, 1);
  camera.cx = k.at<double>(0, 2);
  camera.cy = k.at<double>(1, 2);
  if (k.at<double>(0, 1) != 0.0) {
    throw InputError(path + ": camera_matrix: a skewed camera matrix is not supported");
  }
  if (!dist.empty()) {
    dist.convertTo(dist, CV_64F);
    dist = dist.reshape(1, 1);
    camera.distortion.assign(dist.begin<double>(), dist.end<double>());
  }
  try {
    camera.Check();
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  return camera;
}

}  // namespace groundcal
