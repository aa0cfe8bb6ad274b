// The paper's closed-form solution (eq. 8-10, exact; geometry.md, "Closed form") for every
// situation: (a) three or more lines and the vanishing point, (b) three or more lines without
// it, (c) two lines and the vanishing point with the lateral position known, (d) two lines
// without it, lateral known, (e) six or more ground points laid out as lines; any number of
// lines, line sets in any ground direction, and several sets in one frame.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/result.h"

namespace groundcal {

// The paper's image kinds, Section IV.
enum class Situation {
  kAuto,  // the richest situation the frame's observations allow
  kA,     // >= 3 lines + vanishing point (one point per line suffices)
  kB,     // >= 3 lines, >= 2 points each, no vanishing point
  kC,     // 2 lines + vanishing point, known lateral
  kD,     // 2 lines, >= 2 points each, known lateral
  kE,     // >= 6 ground points forming >= 3 lines parallel to X (the double rectangle)
};
const char* SituationName(Situation situation);     // "auto", "a", ... "e"
Situation ParseSituation(const std::string& name);  // throws InputError

// What to do with several line sets (of different directions) in one frame.
enum class MultiSetMode {
  kAll,   // rotation from all sets together, position from every line of every set
  kBest,  // the rotation of the set with the most lines (the widest offset span among equals)
          // alone; the position from every line of every set
};
const char* MultiSetModeName(MultiSetMode mode);
MultiSetMode ParseMultiSetMode(const std::string& name);  // throws InputError

struct ClosedFormOptions {
  // Which situation to solve; kAuto picks per frame.
  Situation situation = Situation::kAuto;
  // Several line sets in one frame: all together by default.
  MultiSetMode multi_set = MultiSetMode::kAll;
  // Offsets of the lines used must span at least this much (m); two lines closer than this
  // count as "equal offsets".
  double min_offset_span = 0.005;
  // Line normals whose stacked matrix has singular values s2 / s1 below this are one line
  // seen several times (no vanishing direction can be found).
  double min_normal_condition = 1e-6;
  // A candidate pose must send at least this fraction of the observed pixels down to the
  // ground (cheirality).
  double min_cheirality_fraction = 0.5;
  // Fit each image line with outlier rejection (FitLineRejectingOutliers): for detections with
  // gross errors. Off by default: with Gaussian noise alone it only costs a little efficiency.
  bool reject_outliers = false;
  // Distance (px) within which a point supports a line in that fit: a few times the pixel noise.
  double outlier_threshold = 2.0;

  void Check() const;  // throws InputError
};

// One line set as seen in one frame, in ideal (undistorted) pixels.
struct LineSetView {
  std::string name;                                  // for messages
  double direction_deg = 0.0;                        // the set's ground direction
  std::vector<double> offsets;                       // offset of each observed line
  std::vector<std::vector<Eigen::Vector2d>> points;  // ideal pixels on each observed line
  std::optional<Eigen::Vector2d> vanishing_point;    // ideal pixel, situations a and c
};

struct ClosedFormSolution {
  GroundFromCamera pose;    // X of the centre is camera_x unless x_observed
  bool x_observed = false;  // true when line sets in two directions fixed X too
  double rms_px = 0.0;      // RMS pixel distance of the points used to their predicted lines
  int points = 0;           // number of points used
  Situation situation = Situation::kAuto;  // the situation solved
  // Line sets of the frame that were observed but not used, each with the reason
  // ("line set grid_y: two lines have equal offsets (0.000000 m); not used").
  std::vector<std::string> warnings;

  GroundPose Pose() const { return pose.ToPose(x_observed); }
  // RMS above is over every point given, outliers included.
};

// One line set. With `known_lateral`, two lines suffice (situations c, d); with three or more
// lines a known lateral is not used. Throws DegenerateError with the reason.
ClosedFormSolution SolveLineSet(const Eigen::Matrix3d& K, const LineSetView& view, double camera_x,
                                std::optional<double> known_lateral,
                                const ClosedFormOptions& options = {});

// Several line sets seen in one frame (any directions). A solution near pitch +-90 has
// YawRollWarning among its warnings (and so have SolveLineSet's, SolveFrame's and
// SolveDataset's frames).
ClosedFormSolution SolveLineSets(const Eigen::Matrix3d& K, const std::vector<LineSetView>& views,
                                 double camera_x, std::optional<double> known_lateral,
                                 const ClosedFormOptions& options = {});

// The line-set views of a frame in ideal pixels (undistorted), grouped by set in the order of
// dataset.line_sets. With `use_vanishing_points` false the frame's vanishing points are left out.
std::vector<LineSetView> FrameLineSetViews(const Dataset& dataset, const Frame& frame,
                                           bool use_vanishing_points = true);

// Situation e: the frame's ground points grouped into lines parallel to X (equal Y), as one
// view with direction 0. Throws DegenerateError when they do not form >= 3 lines of >= 2 points.
LineSetView GroundPointLineView(const Dataset& dataset, const Frame& frame);

// Within this many degrees of pitch +-90 (a camera looking straight down, or up), yaw and roll
// turn the camera about nearly one axis: errors in the rotation reach them magnified by
// 1 / cos(pitch) (115 times here), and at +-90 only their combination is defined.
constexpr double kYawRollSeparationDeg = 0.5;

// "" for a pose whose yaw and roll are separable; otherwise the warning that a frame's result
// carries: the camera looks straight down (up), yaw and roll are not separable, and the
// combination that is observed, roll - yaw (roll + yaw looking up), in degrees.
std::string YawRollWarning(const GroundPose& pose);

// One frame, with the situation of `options` (or picked). Throws DegenerateError naming the
// frame and line set.
ClosedFormSolution SolveFrame(const Dataset& dataset, const Frame& frame,
                              const ClosedFormOptions& options = {});

// The closed form's checks of one line set's observations, without solving: two of its lines
// with equal offsets, or offsets spanning less than min_offset_span; a line of two or more
// points that all coincide (with the vanishing point: that coincide with it); the set's image
// lines seen as one line. A line of one point without the vanishing point fixes no image line
// and is not checked. Throws DegenerateError with the closed form's reason. The refinement runs
// it on every frame, so that it does not refine, from the other frames' blocks, observations
// that the closed form refuses for their geometry.
void CheckLineSetObservations(const Eigen::Matrix3d& K, const LineSetView& view,
                              const ClosedFormOptions& options = {});

// One frame of SolveDataset's result (the frame checked by the caller; not a `rejected` one):
// its pose, or the reason it cannot be solved. `dataset` gives the camera and line sets (its
// frames are not used), for frames read one by one (groundcal solve).
FrameResult SolveFrameResult(const Dataset& dataset, const Frame& frame,
                             const ClosedFormOptions& options = {});

// Every frame; a frame that cannot be solved gets its error and the others are still solved.
Result SolveDataset(const Dataset& dataset, const ClosedFormOptions& options = {},
                    const std::string& dataset_name = "");

// The paper's eq. (8) for three lines: with B_k the line normals' ratios in the basis
// (e1, e2) around the vanishing direction and a_k the offsets, the tangent T of the roll about
// the vanishing direction solves (B1-B2)(a1-a3)(1+B3 T) = (B1-B3)(a1-a2)(1+B2 T). Exposed for
// tests; SolveLineSet uses the equivalent projective form that also takes more lines.
double RollTangentFromThreeLines(const Eigen::Vector3d& B, const Eigen::Vector3d& offsets);

}  // namespace groundcal
