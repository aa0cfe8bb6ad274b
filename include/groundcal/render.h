// The renderer with exact truth (groundcal render): the images a scenario's camera would take on
// its drive, and a dataset with the true pose and the image of every frame (no lines: those are
// for a detector to find). Part of the simulation layer (src/sim/render*.cc, OpenCV imgproc and
// imgcodecs private).
//
// Every pixel is the mean of s x s sub-pixel rays (a rotated grid: the s^2 rays of a pixel have
// s^2 distinct columns and rows, so that a vertical or horizontal edge's coverage is resolved in
// steps of 1/s^2). Each ray is the raw sub-pixel undistorted through the camera model
// (UndistortPixels, camera.h), turned into G by the frame's true pose (R_gc, p_g = R_gc p_c + t)
// and intersected with the ground plane Z = 0 of G: an obstacle's box where the ray enters one
// first (the appearance's `obstacles`, in the road frame), the sky where it does not go down, else
// the chessboard, a marking (within width / 2 of a line's centre, dashes along the line; past the
// appearance's `curve` start the lines are concentric arcs) or the ground (its grey, or beyond an
// edge line the far surface's) with its texture, all fixed to the road frame. Then the Gaussian
// blur, the noise, 8 bits.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "groundcal/pose.h"
#include "groundcal/simulator.h"

namespace groundcal {

// A grey image, row-major: value(i, j) = values[j * width + i].
template <typename T>
struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<T> values;
  T at(int i, int j) const { return values[static_cast<std::size_t>(j) * width + i]; }
};

class GroundRenderer {
 public:
  // Checks the scenario (InputError as Scenario::Check; it must have an `appearance`) and
  // undistorts the sub-pixel rays of its camera once. `line_offsets` are the lines' true offsets
  // per set (FrameSimulator::true_offsets; empty: the scenario's listed ones). Keeps a reference
  // to `scenario`.
  explicit GroundRenderer(const Scenario& scenario,
                          std::vector<std::vector<double>> line_offsets = {});
  ~GroundRenderer();
  GroundRenderer(const GroundRenderer&) = delete;
  GroundRenderer& operator=(const GroundRenderer&) = delete;

  // The scene seen from `camera` (a pose in G), whose X origin lies at road X `ground_origin_x`:
  // the supersampled grey levels before blur and noise, not rounded.
  GreyImage<float> Shade(const GroundFromCamera& camera, double ground_origin_x) const;
  // Shade, then the blur, the noise of frame `frame` (seeded by the scenario's seed and the
  // frame) and rounding to 8 bits.
  GreyImage<std::uint8_t> Render(const GroundFromCamera& camera, double ground_origin_x,
                                 int frame) const;
  // The image's file bytes in the appearance's format (PNG, or JPEG of its quality).
  std::string Encode(const GreyImage<std::uint8_t>& image) const;
  // "png" or "jpg".
  std::string Extension() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Renders every frame of `scenario` into the folder `out_dir` (000000.png ..., each image named
// by its frame's id, so that a detector taking the id from the file's stem gives the same ids;
// dataset.json: the simulator's camera, line sets and frames with their truth and `image`, no
// lines; and camera.json: the camera alone, a camera file for detect's --camera), through
// OutputFolder: the folder's files appear when every frame is done, and a
// failure leaves nothing. `progress(done, total)` is called after each frame when given.
void RenderScenario(const Scenario& scenario, const std::string& out_dir,
                    const std::function<void(int, int)>& progress = {});

}  // namespace groundcal
