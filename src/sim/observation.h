// Observing the ground from one frame's camera: the raw pixels of ground points (distortion,
// noise, rounding, the image border), the observed lines, vanishing points and ground points of
// a frame. Internal to the simulation layer; the checkerboard session uses the pixel side.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/road.h"
#include "groundcal/simulator.h"
#include "random_streams.h"

namespace groundcal::sim {

// What every observation of one simulation reads.
struct Context {
  const Scenario& scenario;
  const CameraIntrinsics& camera;
  Eigen::Matrix3d K;
  const RoadProfile& road;
};

// One frame's pose and its road.
struct FrameGeometry {
  GroundFromCamera pose;         // in G (of the dataset), as a reader rebuilds it from truth
  double ground_origin_x = 0.0;  // the road X of G's origin (FrameMotion::ground_origin_x)
};

// ---- pixels ----------------------------------------------------------------------------------

// The raw pixels of ideal pixels, or nullopt where the camera model cannot be trusted: ideal
// pixels outside the image widened by `widen` image sizes on each side, and raw pixels that do
// not undistort back to their ideal pixel (the distortion polynomial folding over).
std::vector<std::optional<Eigen::Vector2d>> RawPixels(
    const CameraIntrinsics& camera, const std::vector<std::optional<Eigen::Vector2d>>& ideal,
    double widen);

// Rounds a raw pixel to observation.pixel_decimals decimals (shorter files), if set.
Eigen::Vector2d Quantize(const Context& c, const Eigen::Vector2d& pixel);

// Whether a pixel lies in the image, at least `margin` px inside its border.
bool InImage(const CameraIntrinsics& camera, const Eigen::Vector2d& p, double margin = 0.0);

// ---- observations of one frame ---------------------------------------------------------------

// The observed line of `set` at the true offset `offset`: its raw pixels, near to far, with
// noise and outliers (those outside the image dropped).
std::vector<Eigen::Vector2d> ObserveLine(const Context& c, const FrameGeometry& g,
                                         const LineSet& set, double offset, Random& rng);

// The noisy raw vanishing point of `set`, or nullopt when it lies at infinity or too far
// outside the image for the camera model.
std::optional<Eigen::Vector2d> ObserveVanishingPoint(const Context& c, const FrameGeometry& g,
                                                     const LineSet& set, Random& rng);

// Adds to `frame` the ground points at `places` (m ahead of the camera, Y) that are in the image.
void ObserveGroundPoints(const Context& c, const FrameGeometry& g,
                         const std::vector<Eigen::Vector2d>& places, Random& rng, Frame* frame);

}  // namespace groundcal::sim
