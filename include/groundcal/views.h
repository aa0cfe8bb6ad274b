// Pictures that show whether a calibration is right: the photo with the detections and the
// target drawn back with the estimated pose (overlay), and the ground seen from above through the
// estimated pose (bird's-eye view), where a wrong pose shows as markings that converge, diverge
// or miss the target's lines. OpenCV's drawing and remapping; BGR 8-bit images.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/result.h"

namespace cv {
class Mat;
}  // namespace cv

namespace groundcal {

struct ViewOptions {
  // The ground shown: from `near` to `far` metres ahead of the camera's X, `half_width` metres
  // either side of Y = 0 (the lines' frame), at `metres_per_pixel` (the bird's-eye view).
  double near = 2.0;
  double far = 40.0;
  double half_width = 8.0;
  double metres_per_pixel = 0.02;
  double grid_step = 1.0;   // m, the overlay's ground grid
  bool draw_target = true;  // the bird's-eye view's target lines (dashed: 0.5 m every 2 m)

  // Finite, 0 <= near < far, half_width > 0, metres_per_pixel > 0, the view at most 20 000
  // pixels a side, grid_step > 0. Throws InputError naming the option.
  void Check() const;
};

// The photo (any depth and channels, as ToGrey8 takes; drawn on in colour) of `frame` of
// `dataset`, with: its detected points coloured by line, each line's fit, each set's vanishing
// point; and, with the frame's `result` when it was solved: the horizon, the target's lines and
// a ground grid of grid_step projected with its pose (10, 100... times coarser where more than
// 200 of its lines would span the view), and the residual RMS. A frame refused (`rejected`) or
// that the method could not solve says why, in red. Only what lies within `far` of the camera is
// projected, a bounded number of points: the time and memory a picture takes do not depend on
// the pose (one at X = 1e16, or 1e300 m to the side, draws no ground, as fast as any other).
cv::Mat DrawOverlay(const cv::Mat& photo, const Dataset& dataset, const Frame& frame,
                    const FrameResult* result, const ViewOptions& options = {});

// The ground seen from above (forward up, left on the left) through `pose`: each pixel the
// photo's grey at the ground point's image (through the camera's distortion), black where the
// ground is not in view; the lines of `sets` drawn at their offsets where they cross the view,
// and a tick every 5 m ahead (every 50, 500 m... where that would be more than 200 ticks).
// `camera_x` is the camera's X where the pose has none. Time and memory as the overlay's: the
// view's size, not the pose.
cv::Mat BirdsEyeView(const cv::Mat& photo, const CameraIntrinsics& camera, const GroundPose& pose,
                     double camera_x, const std::vector<LineSet>& sets,
                     const ViewOptions& options = {});
// The same from the image file `photo` (read by OpenCV; InputError "PATH: cannot read the image"),
// as PNG bytes.
std::string OverlayPng(const std::string& photo, const Dataset& dataset, const Frame& frame,
                       const FrameResult* result, const ViewOptions& options = {});
std::string BirdsEyePng(const std::string& photo, const CameraIntrinsics& camera,
                        const GroundPose& pose, double camera_x, const std::vector<LineSet>& sets,
                        const ViewOptions& options = {});

// The bird's-eye view's pixel (column, row; continuous) of the ground point (X, Y), for a
// camera at X = `camera_x`.
Eigen::Vector2d BirdsEyePixel(const Eigen::Vector2d& ground, double camera_x,
                              const ViewOptions& options = {});

}  // namespace groundcal
