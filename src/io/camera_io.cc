// Camera files: OpenCV's calibration YAML/XML through cv::FileStorage.
#include <opencv2/core.hpp>
#include <string>

#include "groundcal/camera.h"
#include "groundcal/error.h"

namespace groundcal {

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
