// Pinhole camera with OpenCV's distortion model.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace groundcal {

// Intrinsics as in OpenCV: K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], pixels with the origin at
// the centre of the top-left pixel, i to the right and j down.
struct CameraIntrinsics {
  int width = 0;    // image width in pixels (> 0)
  int height = 0;   // image height in pixels (> 0)
  double fx = 0.0;  // focal length in pixels, horizontal
  double fy = 0.0;  // focal length in pixels, vertical
  double cx = 0.0;  // principal point
  double cy = 0.0;
  // OpenCV's order (k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, tau_x, tau_y]]]]): 0, 4, 5, 8,
  // 12 or 14 numbers; empty means no distortion.
  std::vector<double> distortion;

  Eigen::Matrix3d K() const;
  Eigen::Matrix3d KInverse() const;
  // True when any distortion coefficient is non-zero.
  bool HasDistortion() const;
  // Throws InputError "<source>: <path>.fx: ..." naming the field and the limit it breaks:
  // positive image size up to kMaxImageSide; finite numbers; fx and fy giving a field of view
  // across the image's longer side between kMinFieldOfViewDeg and kMaxFieldOfViewDeg, with
  // fx / fy within kMaxPixelAspect; the principal point at most one image size outside the
  // image (as pixels, dataset-format.md); 0, 4, 5, 8, 12 or 14 distortion coefficients, the
  // sensor tilt within kMaxSensorTiltDeg, and a distortion that is one to one out to the image
  // corner farthest from the principal point (see the .cc).
  void Check(const std::string& source = "<camera>", const std::string& path = "camera") const;
};

// The plausibility limits of CameraIntrinsics::Check, which no real pinhole camera breaks
// (fisheye lenses are not this model). 100 000 pixels per side is several times the largest
// sensor made; 1 deg is a 2000 mm lens on a full-frame sensor; 179 deg is beyond any rectilinear
// lens (at 85 deg from the axis a pinhole image is stretched 130 times radially); real pixels are
// square to a few percent, and a 2x anamorphic lens on half-height video fields makes 4.
// Scheimpflug cameras tilt their sensors by 10 to 30 deg.
constexpr int kMaxImageSide = 100000;
constexpr double kMinFieldOfViewDeg = 1.0;
constexpr double kMaxFieldOfViewDeg = 179.0;
constexpr double kMaxPixelAspect = 4.0;
constexpr double kMaxSensorTiltDeg = 45.0;  // tau_x, tau_y of the 14-coefficient model

// Raw (distorted) pixels to ideal pinhole pixels with the same K: Newton's method on OpenCV's
// distortion model with its analytic Jacobian, started from the series inverse of the radial
// part (exact to ~1e-13 px), accepting a root only where the model is a valid lens (positive
// Jacobian determinant and radial factor). A tilted sensor, and points where Newton does not
// converge, fall back to OpenCV's cv::undistortPoints run to convergence.
std::vector<Eigen::Vector2d> UndistortPixels(const CameraIntrinsics& camera,
                                             const std::vector<Eigen::Vector2d>& raw);
Eigen::Vector2d UndistortPixel(const CameraIntrinsics& camera, const Eigen::Vector2d& raw);

// Ideal pinhole pixels to raw (distorted) pixels, with OpenCV's projectPoints (all 14
// coefficients, including the tilted sensor).
std::vector<Eigen::Vector2d> DistortPixels(const CameraIntrinsics& camera,
                                           const std::vector<Eigen::Vector2d>& ideal);
Eigen::Vector2d DistortPixel(const CameraIntrinsics& camera, const Eigen::Vector2d& ideal);

// Reads OpenCV's calibration file (YAML or XML through cv::FileStorage) with the keys
// `camera_matrix`, `distortion_coefficients`, `image_width`, `image_height`, as written by
// OpenCV's calibration sample (opencv-doc's `left_intrinsics.yml`). Bounded: a file longer than
// 1 MiB, holding a NUL byte, nested deeper than 64 levels, or with a matrix that declares a size
// which is not an integer or more than 9 (camera) / 14 (distortion) elements is refused before
// OpenCV parses or allocates it. Throws InputError naming the file (also for OpenCV's own
// errors); the camera read is checked with CameraIntrinsics::Check. Part of the formats layer
// (src/io/camera_io.cc).
CameraIntrinsics ReadOpenCvIntrinsics(const std::string& path);

// Reads a camera file of any of the formats of dataset-format.md ("Camera files"), told by the
// content, not the extension: the first character that is not white space is `{` or `[` for
// JSON (OpenCV's JSON when the object has `camera_matrix`, otherwise a groundcal dataset's
// `camera` object, read by the dataset's own reader: unknown keys refused, JSON paths in
// messages), `<` for OpenCV's XML, anything else YAML: ROS's camera_info (camera_calibration
// _parsers: `image_width`, `image_height`, `camera_matrix: {rows, cols, data}`,
// `distortion_model: plumb_bob | rational_polynomial` with 5 or 8 `distortion_coefficients`;
// other models are refused) when it has `distortion_model` or a plain `camera_matrix` map with
// `data`, otherwise OpenCV's YAML (the "%YAML:1.0" header may be missing). The limits of
// ReadOpenCvIntrinsics hold for every format (1 MiB, no NUL byte, nesting 64, matrix sizes); JSON
// goes through the JSON readers' parser. Throws InputError naming the file and what is wrong;
// the camera is checked with CameraIntrinsics::Check.
CameraIntrinsics ReadCameraFile(const std::string& path);

}  // namespace groundcal
