// Scenario::Check: every option of a scenario against its range, and the options against each
// other (the observed lines against the situation, the line sets against the ground frame).
#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "appearance.h"
#include "checks.h"
#include "groundcal/simulator.h"
#include "json_reader.h"
#include "observation_plan.h"

namespace groundcal {
namespace {

using internal::FormatNumber;
using internal::JsonPathIndex;
using internal::JsonPathKey;
using sim::CheckFinite;
using sim::CheckNonNegative;
using sim::CheckPositive;
using sim::Fail;

// Whether a set's direction is parallel to X (0 or 180 degrees, up to rounding).
bool ParallelToX(double direction_deg) {
  const double r = std::remainder(direction_deg, 180.0);
  return std::abs(r) < 1e-12;
}

void CheckCamera(const CameraIntrinsics& camera) {
  if (camera.width <= 0) Fail("camera.width", "must be > 0, got " + std::to_string(camera.width));
  if (camera.height <= 0) {
    Fail("camera.height", "must be > 0, got " + std::to_string(camera.height));
  }
  CheckPositive("camera.fx", camera.fx);
  CheckPositive("camera.fy", camera.fy);
  CheckFinite("camera.cx", camera.cx);
  CheckFinite("camera.cy", camera.cy);
  const size_t n = camera.distortion.size();
  if (!(n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14)) {
    Fail("camera.distortion",
         "OpenCV takes 0, 4, 5, 8, 12 or 14 coefficients, got " + std::to_string(n));
  }
  for (size_t k = 0; k < n; ++k) {
    CheckFinite(JsonPathIndex("camera.distortion", k), camera.distortion[k]);
  }
}

void CheckMount(const MountOptions& mount) {
  CheckFinite("mount.yaw", mount.yaw);
  if (!(std::isfinite(mount.pitch) && std::abs(mount.pitch) < 90.0)) {
    Fail("mount.pitch", "must be within (-90, 90) deg, got " + FormatNumber(mount.pitch));
  }
  CheckFinite("mount.roll", mount.roll);
  CheckPositive("mount.height", mount.height);
  CheckFinite("mount.lateral", mount.lateral);
  CheckFinite("mount.x", mount.x);
}

// The changed mount obeys the mount's rules (mount_change.<key> named: its pitch within (-90, 90),
// its height > 0).
void CheckMountChange(const MountOptions& mount, const MountChange& change) {
  CheckNonNegative("mount_change.time", change.time);
  CheckFinite("mount_change.yaw", change.yaw);
  CheckFinite("mount_change.pitch", change.pitch);
  CheckFinite("mount_change.roll", change.roll);
  CheckFinite("mount_change.height", change.height);
  CheckFinite("mount_change.lateral", change.lateral);
  if (!(std::abs(mount.pitch + change.pitch) < 90.0)) {
    Fail("mount_change.pitch", "moves the mount's pitch to " +
                                   FormatNumber(mount.pitch + change.pitch) +
                                   " deg, outside (-90, 90)");
  }
  if (!(mount.height + change.height > 0.0)) {
    Fail("mount_change.height", "moves the mount's height to " +
                                    FormatNumber(mount.height + change.height) + " m, not > 0");
  }
}

void CheckWander(const std::string& path, const Wander& wander, const std::string& amplitude_key) {
  CheckNonNegative(path + "." + amplitude_key, wander.amplitude);
  CheckPositive(path + ".wavelength", wander.wavelength);
  CheckFinite(path + ".phase_deg", wander.phase_deg);
}

void CheckDrive(const DriveOptions& drive) {
  CheckNonNegative("drive.speed", drive.speed);
  CheckPositive("drive.fps", drive.fps);
  if (drive.frames < 1 || drive.frames > 1000000) {
    Fail("drive.frames", "must be in [1, 1000000], got " + std::to_string(drive.frames));
  }
  CheckFinite("drive.start_x", drive.start_x);
  CheckWander("drive.lateral_wander", drive.lateral_wander, "amplitude");
  CheckWander("drive.heading_wander", drive.heading_wander, "amplitude_deg");
}

void CheckLineSets(const std::vector<LineSet>& line_sets, GroundFrame ground_frame) {
  if (line_sets.empty()) Fail("line_sets", "needs at least one line set");
  std::set<std::string> names;
  for (size_t i = 0; i < line_sets.size(); ++i) {
    const LineSet& set = line_sets[i];
    const std::string path = JsonPathIndex("line_sets", i);
    if (set.name.empty()) Fail(path + ".name", "must not be empty");
    if (!names.insert(set.name).second) {
      Fail(path + ".name", "\"" + set.name + "\" is used by an earlier line set");
    }
    CheckFinite(path + ".direction_deg", set.direction_deg);
    if (ground_frame == GroundFrame::kVehicle && !ParallelToX(set.direction_deg)) {
      Fail(path + ".direction_deg",
           "drive.ground_frame \"vehicle\" needs every line set parallel to X (0 or 180 deg), "
           "got " +
               FormatNumber(set.direction_deg) + "; use \"road\"");
    }
    if (set.offsets.size() < 2) {
      Fail(path + ".offsets",
           "needs at least 2 offsets, got " + std::to_string(set.offsets.size()));
    }
    for (size_t k = 0; k < set.offsets.size(); ++k) {
      CheckFinite(JsonPathIndex(path + ".offsets", k), set.offsets[k]);
      for (size_t j = 0; j < k; ++j) {
        if (set.offsets[j] == set.offsets[k]) {
          Fail(JsonPathIndex(path + ".offsets", k),
               "equals offsets[" + std::to_string(j) + "]; offsets must be distinct");
        }
      }
    }
    CheckNonNegative(path + ".offset_sigma", set.offset_sigma);
  }
}

// The scalar options of the observation.
void CheckObservationOptions(const ObservationOptions& o) {
  const Situation situation = o.situation;
  if (situation == Situation::kAuto) {
    Fail("observation.situation", "must be one of \"a\" .. \"e\"");
  }
  const bool vanishing_point = o.vanishing_point.value_or(sim::DefaultVanishingPoint(situation));
  if (o.points_per_line < 1) {
    Fail("observation.points_per_line", "must be >= 1, got " + std::to_string(o.points_per_line));
  }
  if (situation != Situation::kE && !vanishing_point && o.points_per_line < 2) {
    Fail("observation.points_per_line",
         "must be >= 2 without a vanishing point (a line needs two points), got " +
             std::to_string(o.points_per_line));
  }
  CheckFinite("observation.range[0]", o.range_near);
  CheckFinite("observation.range[1]", o.range_far);
  if (!(o.range_far > o.range_near)) {
    Fail("observation.range", "must be [near, far] with near < far, got [" +
                                  FormatNumber(o.range_near) + ", " + FormatNumber(o.range_far) +
                                  "]");
  }
  CheckPositive("observation.half_width", o.half_width);
  CheckNonNegative("observation.sigma_px", o.sigma_px);
  if (!(o.outlier_fraction >= 0.0 && o.outlier_fraction <= 1.0)) {
    Fail("observation.outlier_fraction",
         "must be in [0, 1], got " + FormatNumber(o.outlier_fraction));
  }
  CheckNonNegative("observation.outlier_px[0]", o.outlier_min_px);
  CheckNonNegative("observation.outlier_px[1]", o.outlier_max_px);
  if (o.outlier_max_px < o.outlier_min_px) {
    Fail("observation.outlier_px", "must be [min, max] with min <= max");
  }
  if (o.vanishing_point_sigma_px) {
    CheckNonNegative("observation.vanishing_point_sigma_px", *o.vanishing_point_sigma_px);
  }
  CheckNonNegative("observation.lateral_sigma", o.lateral_sigma);
  if (o.pixel_decimals && (*o.pixel_decimals < 0 || *o.pixel_decimals > 12)) {
    Fail("observation.pixel_decimals",
         "must be in [0, 12], got " + std::to_string(*o.pixel_decimals));
  }
}

// The observed lines against the line sets and the situation, situation e's rectangle and the
// markers.
void CheckObservedGround(const Scenario& s) {
  const ObservationOptions& o = s.observation;
  const Situation situation = o.situation;
  for (const auto& [name, indices] : o.lines) {
    const std::string path = JsonPathKey("observation.lines", name);
    const auto set =
        std::find_if(s.line_sets.begin(), s.line_sets.end(),
                     [&set_name = name](const LineSet& l) { return l.name == set_name; });
    if (set == s.line_sets.end()) Fail(path, "no line set is called \"" + name + "\"");
    std::set<int> seen;
    for (size_t k = 0; k < indices.size(); ++k) {
      const int index = indices[k];
      if (index < 0 || index >= static_cast<int>(set->offsets.size())) {
        Fail(JsonPathIndex(path, k), "line index " + std::to_string(index) +
                                         " is out of range (the set has " +
                                         std::to_string(set->offsets.size()) + " lines)");
      }
      if (!seen.insert(index).second) Fail(JsonPathIndex(path, k), "line listed twice");
    }
  }
  if (situation != Situation::kE) {
    const std::vector<std::vector<int>> observed = sim::ObservedLines(s);
    const bool two_lines = sim::TwoLineSituation(situation);
    for (size_t i = 0; i < s.line_sets.size(); ++i) {
      const size_t n = observed[i].size();
      const std::string where = o.lines.count(s.line_sets[i].name) > 0
                                    ? JsonPathKey("observation.lines", s.line_sets[i].name)
                                    : JsonPathIndex("line_sets", i) + ".offsets";
      if (two_lines && n != 2) {
        Fail(where, std::string("situation ") + SituationName(situation) +
                        " observes exactly 2 lines per set, got " + std::to_string(n));
      }
      if (!two_lines && n < 3) {
        Fail(where, std::string("situation ") + SituationName(situation) +
                        " observes at least 3 lines per set, got " + std::to_string(n));
      }
    }
  }

  CheckFinite("observation.rectangle.ahead[0]", o.rectangle_ahead[0]);
  CheckFinite("observation.rectangle.ahead[1]", o.rectangle_ahead[1]);
  if (situation == Situation::kE) {
    if (o.rectangle_ahead[0] == o.rectangle_ahead[1]) {
      Fail("observation.rectangle.ahead", "the two distances must differ");
    }
    const std::vector<double> ys = sim::RectangleY(s);
    const std::string path = "observation.rectangle.y";
    if (ys.size() != 3) {
      Fail(path,
           "situation e needs 3 lines (give rectangle.y, or a first line set with >= 3 "
           "offsets), got " +
               std::to_string(ys.size()));
    }
    for (size_t k = 0; k < ys.size(); ++k) {
      CheckFinite(JsonPathIndex(path, k), ys[k]);
      for (size_t j = 0; j < k; ++j) {
        if (ys[j] == ys[k]) Fail(JsonPathIndex(path, k), "the three Y values must be distinct");
      }
    }
  }
  for (size_t k = 0; k < o.markers.size(); ++k) {
    const std::string path = JsonPathIndex("observation.markers", k);
    CheckFinite(JsonPathIndex(path, 0), o.markers[k].x());
    CheckFinite(JsonPathIndex(path, 1), o.markers[k].y());
  }
}

// A real board has tens of corners a side; these bounds keep a session to a few hundred MB.
constexpr int kMaxBoardSide = 1000;
constexpr long long kMaxBoardCorners = 10000000;

void CheckCheckerboard(const CheckerboardOptions& c) {
  if (c.columns < 2 || c.rows < 2) {
    Fail("checkerboard.pattern", "needs at least 2 x 2 inner corners, got [" +
                                     std::to_string(c.columns) + ", " + std::to_string(c.rows) +
                                     "]");
  }
  if (c.columns > kMaxBoardSide || c.rows > kMaxBoardSide) {
    Fail("checkerboard.pattern",
         "at most " + std::to_string(kMaxBoardSide) + " inner corners a side are simulated, got [" +
             std::to_string(c.columns) + ", " + std::to_string(c.rows) + "]");
  }
  CheckPositive("checkerboard.square", c.square);
  if (c.views < 1 || c.views > 10000) {
    Fail("checkerboard.views", "must be in [1, 10000], got " + std::to_string(c.views));
  }
  const long long corners = static_cast<long long>(c.columns) * c.rows * c.views;
  if (corners > kMaxBoardCorners) {
    Fail("checkerboard.views", std::to_string(c.views) + " views of " + std::to_string(c.columns) +
                                   " x " + std::to_string(c.rows) + " corners make " +
                                   std::to_string(corners) + " corners; at most " +
                                   std::to_string(kMaxBoardCorners) + " are simulated");
  }
  CheckNonNegative("checkerboard.sigma_px", c.sigma_px);
  if (c.board_origin_on_ground) {
    CheckFinite("checkerboard.board_origin_on_ground[0]", c.board_origin_on_ground->x());
    CheckFinite("checkerboard.board_origin_on_ground[1]", c.board_origin_on_ground->y());
  }
  CheckNonNegative("checkerboard.max_shift[0]", c.max_shift_x);
  CheckNonNegative("checkerboard.max_shift[1]", c.max_shift_y);
  CheckNonNegative("checkerboard.max_rotation_deg", c.max_rotation_deg);
  CheckNonNegative("checkerboard.margin_px", c.margin_px);
}

}  // namespace

void Scenario::Check() const {
  CheckCamera(camera);
  CheckMount(mount);
  if (mount_change) CheckMountChange(mount, *mount_change);
  CheckPositive("vehicle.wheelbase", vehicle.wheelbase);
  CheckPositive("vehicle.track", vehicle.track);
  road.Check();
  CheckDrive(drive);
  CheckLineSets(line_sets, drive.ground_frame);
  CheckObservationOptions(observation);
  CheckObservedGround(*this);
  if (checkerboard) CheckCheckerboard(*checkerboard);
  if (appearance) sim::CheckAppearance(*this);
}

}  // namespace groundcal
