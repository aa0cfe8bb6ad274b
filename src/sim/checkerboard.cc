// The checkerboard session (checkerboard.h).
#include "checkerboard.h"

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "checks.h"
#include "groundcal/projection.h"
#include "json_reader.h"
#include "random_streams.h"

namespace groundcal::sim {
namespace {

// Attempts to place each non-reference checkerboard view.
constexpr int kPlacementAttempts = 1000;

struct BoardPlacement {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // of the inner-corner grid, in G
  double rotation = 0.0;                             // rad, about Z
};

// The corners' ground positions in OpenCV's row-major order: corner (r, c) is at board
// coordinates (c sq, r sq, 0), i.e. origin + (c sq, -r sq) for the unrotated board.
std::vector<Eigen::Vector2d> BoardCorners(const CheckerboardOptions& b, const BoardPlacement& at) {
  const Eigen::Rotation2Dd rotation(at.rotation);
  const Eigen::Vector2d half((b.columns - 1) * b.square / 2.0, -(b.rows - 1) * b.square / 2.0);
  std::vector<Eigen::Vector2d> corners;
  for (int r = 0; r < b.rows; ++r) {
    for (int col = 0; col < b.columns; ++col) {
      const Eigen::Vector2d local(col * b.square, -r * b.square);
      corners.push_back(at.centre + rotation * (local - half));
    }
  }
  return corners;
}

// The raw corners when every one of them is in the image (with the margin).
std::optional<std::vector<Eigen::Vector2d>> SeeBoard(const Context& c, const GroundFromCamera& pose,
                                                     const CheckerboardOptions& b,
                                                     const BoardPlacement& at) {
  std::vector<std::optional<Eigen::Vector2d>> ideal;
  for (const Eigen::Vector2d& corner : BoardCorners(b, at)) {
    ideal.push_back(ProjectGroundPoint(c.K, pose, corner));
    if (!ideal.back()) return std::nullopt;
  }
  const auto raw = RawPixels(c.camera, ideal, 0.5);
  std::vector<Eigen::Vector2d> corners;
  for (const auto& p : raw) {
    if (!p || !InImage(c.camera, *p, b.margin_px)) return std::nullopt;
    corners.push_back(*p);
  }
  return corners;
}

Checkerboard SimulateCheckerboard(const Context& c, const GroundFromCamera& pose, Random& place,
                                  Random& noise) {
  const CheckerboardOptions& b = *c.scenario.checkerboard;
  const Eigen::Vector2d half((b.columns - 1) * b.square / 2.0, -(b.rows - 1) * b.square / 2.0);
  BoardPlacement reference;
  if (b.board_origin_on_ground) {
    reference.centre = *b.board_origin_on_ground + half;
    if (!SeeBoard(c, pose, b, reference)) {
      Fail("checkerboard.board_origin_on_ground",
           "the reference board is not entirely in the image (with margin_px " +
               internal::FormatNumber(b.margin_px) + ")");
    }
  } else {
    // The nearest distance ahead at which the board, centred on the camera's Y, is in view.
    std::optional<double> nearest;
    for (double d = 0.05; d < 200.0 && !nearest; d *= 1.02) {
      BoardPlacement at;
      at.centre = Eigen::Vector2d(pose.translation.x() + d, pose.translation.y());
      if (SeeBoard(c, pose, b, at)) nearest = d;
    }
    if (!nearest) {
      Fail("checkerboard",
           "the board is never entirely in view ahead of the camera; give board_origin_on_ground");
    }
    reference.centre =
        Eigen::Vector2d(pose.translation.x() + 1.25 * *nearest, pose.translation.y());
    if (!SeeBoard(c, pose, b, reference)) {
      reference.centre.x() = pose.translation.x() + *nearest;
    }
  }
  std::vector<BoardPlacement> placements = {reference};
  for (int view = 1; view < b.views; ++view) {
    bool placed = false;
    for (int attempt = 0; attempt < kPlacementAttempts && !placed; ++attempt) {
      BoardPlacement at;
      at.centre = reference.centre + Eigen::Vector2d(place.Uniform(-b.max_shift_x, b.max_shift_x),
                                                     place.Uniform(-b.max_shift_y, b.max_shift_y));
      at.rotation = place.Uniform(-b.max_rotation_deg, b.max_rotation_deg) * kDegToRad;
      if (SeeBoard(c, pose, b, at)) {
        placements.push_back(at);
        placed = true;
      }
    }
    if (!placed) {
      Fail("checkerboard.max_shift", "could not place view " + std::to_string(view) +
                                         " entirely in the image in " +
                                         std::to_string(kPlacementAttempts) +
                                         " tries; make max_shift or max_rotation_deg smaller");
    }
  }
  Checkerboard board;
  board.columns = b.columns;
  board.rows = b.rows;
  board.square = b.square;
  board.reference_view = 0;
  board.board_origin_on_ground = reference.centre - half;
  if (b.board_origin_on_ground) board.board_origin_on_ground = *b.board_origin_on_ground;
  for (const BoardPlacement& at : placements) {
    std::vector<Eigen::Vector2d> corners = *SeeBoard(c, pose, b, at);
    for (Eigen::Vector2d& corner : corners) {
      const double n1 = noise.Normal(), n2 = noise.Normal();
      corner = Quantize(c, corner + b.sigma_px * Eigen::Vector2d(n1, n2));
    }
    board.views.push_back(std::move(corners));
  }
  return board;
}

}  // namespace

Checkerboard SimulateCheckerboardSession(const Context& c, double camera_x) {
  const Scenario& scenario = c.scenario;
  // At rest, level on flat ground, rear axle at (start_x, 0).
  const FrameMotion rest =
      VehicleOnRoad(RoadProfile(), scenario.vehicle, scenario.drive.start_x, 0.0, 0.0);
  GroundFromCamera camera = CameraInRoadFrame(scenario.mount, scenario.vehicle, rest);
  if (scenario.drive.ground_frame == GroundFrame::kVehicle) camera.translation.x() = camera_x;
  const GroundFromCamera pose = GroundFromCamera::FromPose(camera.ToPose(true), camera_x);
  Random place(StreamSeed(scenario.seed, kBoardPlacementStream));
  Random noise(StreamSeed(scenario.seed, kBoardNoiseStream));
  return SimulateCheckerboard(c, pose, place, noise);
}

}  // namespace groundcal::sim
