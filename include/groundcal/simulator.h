// The simulator: a camera on a vehicle driving over a road along painted ground lines, and the
// dataset (dataset-format.md) it would record, with the true pose in every frame. The scenario
// format, key by key, is documented in datasets/README.md.
//
// The model, in the road frame (X along the road, Y left, Z up; the vehicle's nominal centre line
// at Y = 0):
//  - the vehicle's reference point is the centre of its rear axle, at (x, y) with heading psi;
//    the front axle is `wheelbase` ahead, the wheels at +-track/2 across. The four wheels sit on
//    the road surface (SurfaceElevation in road.h);
//  - the body is the plane through the four contacts (least squares; exact for a planar
//    quadrilateral): heave = the mean contact elevation, body pitch = atan of the slope along
//    the heading (front higher = nose up = positive), body roll = atan(slope across * cos pitch)
//    (left higher = positive, geometry.md's roll sign), so that the body's X-Y plane is the
//    fitted plane exactly. Body rotation R_gb = Rz(psi) Ry(-pitch) Rx(roll); the body's centre
//    (mid-wheelbase) lies at the contacts' centroid and height `heave`;
//  - the camera is mounted on the body: its pose in the body frame is `mount` (the pose it has
//    in G when the vehicle stands level on flat ground, with its X `mount.x` ahead of the rear
//    axle), and its pose in G is the body pose composed with the mount.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/road.h"

namespace groundcal {

// The camera's pose on the vehicle when the vehicle stands level on flat ground.
struct MountOptions {
  double yaw = 0.0;      // deg, as GroundPose
  double pitch = 0.0;    // deg
  double roll = 0.0;     // deg
  double height = 1.0;   // m, of the optical centre above the ground (> 0)
  double lateral = 0.0;  // m, of the optical centre left of the vehicle's centre line
  double x = 0.0;        // m, of the optical centre ahead of the rear axle

  // The five numbers as a GroundPose (with x).
  GroundPose Pose() const;
};

// The camera knocked or remounted during the drive: from `time` on (s, the frames' time), its
// mount is `mount` plus these steps (deg and m), for testing an online calibrator's
// re-calibration (groundcal track).
struct MountChange {
  double time = 0.0;     // s, >= 0: the first frame with t >= time has the new mount
  double yaw = 0.0;      // deg
  double pitch = 0.0;    // deg
  double roll = 0.0;     // deg
  double height = 0.0;   // m
  double lateral = 0.0;  // m
};

struct VehicleOptions {
  double wheelbase = 2.7;  // m, rear axle to front axle (> 0)
  double track = 1.6;      // m, between the left and right wheels (> 0)
};

// Where the dataset's ground frame G has its X origin.
enum class GroundFrame {
  // G moves with the vehicle so that the camera's X is camera_position.x (= mount.x) in every
  // frame. Only for line sets parallel to X (which do not change under an X shift).
  kVehicle,
  // G is the road frame: the vehicle drives along X; truth.x grows with the drive.
  kRoad,
};

// A sinusoidal wander as a function of the distance s travelled (m):
// amplitude * sin(2 pi s / wavelength + phase).
struct Wander {
  double amplitude = 0.0;    // m (lateral) or deg (heading), >= 0
  double wavelength = 50.0;  // m, > 0
  double phase_deg = 0.0;    // deg
};

struct DriveOptions {
  double speed = 10.0;   // m/s along X (>= 0); the rear axle is at start_x + speed * t
  double fps = 30.0;     // frames per second (> 0); frame i is at t = i / fps
  int frames = 100;      // number of frames (>= 1)
  double start_x = 0.0;  // m, X of the rear axle in the road frame at frame 0
  GroundFrame ground_frame = GroundFrame::kVehicle;
  // The rear axle's Y (m); the heading follows the path, atan(dy/ds), plus `heading_wander`.
  Wander lateral_wander;
  Wander heading_wander;  // amplitude in deg
};

// How points are laid along a line inside the observed region.
enum class PointSpacing {
  kRange,    // evenly over the part of the line inside the region; those not in the image dropped
  kVisible,  // evenly over the part of that segment that is visible in the image
};

struct ObservationOptions {
  // The paper's situation: a = lines + vanishing point, b = lines (>= 2 points each), c = two
  // lines + vanishing point + lateral, d = two lines + lateral, e = no lines, six ground points
  // as a double rectangle. kAuto is not allowed.
  Situation situation = Situation::kB;
  int points_per_line = 20;  // points laid on each observed line (>= 1; >= 2 without a VP)
  // The observed region of the ground: from `range_near` to `range_far` m ahead of the camera
  // (along X) and within `half_width` m of it across (along Y).
  double range_near = 2.0;
  double range_far = 20.0;
  double half_width = 10.0;
  PointSpacing spacing = PointSpacing::kRange;
  double sigma_px = 0.5;  // Gaussian pixel noise (per coordinate) on every observed pixel
  // Line points turned into outliers: displaced perpendicular to their line by a size drawn
  // uniformly from [outlier_min_px, outlier_max_px] with a random sign (before distortion).
  double outlier_fraction = 0.0;
  double outlier_min_px = 20.0;
  double outlier_max_px = 50.0;
  // Vanishing point of each observed line set: default on in situations a and c only.
  std::optional<bool> vanishing_point;
  std::optional<double> vanishing_point_sigma_px;  // default: sigma_px
  // Known lateral position written to the frames: default on in situations c and d only.
  std::optional<bool> lateral_known;
  double lateral_sigma = 0.0;  // m, Gaussian error of the written lateral
  // The lines observed, by set name: indices into the set's offsets. A set that is not listed
  // is observed with all its lines (situations a, b) or with the two lines nearest the camera
  // (c, d).
  std::map<std::string, std::vector<int>> lines;
  // Situation e: ground points at rectangle_ahead[i] m ahead of the camera on each of the lines
  // Y = rectangle_y[j] (3 values; default: the first three offsets of the first line set).
  std::array<double, 2> rectangle_ahead = {3.0, 6.0};
  std::vector<double> rectangle_y;
  // Markers added to every frame's ground_points: (m ahead of the camera, Y).
  std::vector<Eigen::Vector2d> markers;
  // Round every raw pixel (frames and checkerboard corners) to this many decimals (0..12), for
  // shorter files; default full precision.
  std::optional<int> pixel_decimals;
};

// A checkerboard session at rest: the vehicle stands level on flat ground with its rear axle
// at (drive.start_x, 0), so the camera has the mount pose; the board lies on the ground.
struct CheckerboardOptions {
  int columns = 9;        // inner corners per row (2 .. 1000)
  int rows = 6;           // inner corners per column (2 .. 1000)
  double square = 0.025;  // m (> 0)
  int views = 20;  // views (1 .. 10000, and at most 1e7 corners in all); view 0 is the reference
  double sigma_px = 0.1;  // Gaussian noise of the corners, px
  // Where the reference board's origin (corner (0, 0)) lies in G. Default: the board centred
  // on the camera's Y, at 1.25 times the nearest distance at which it is entirely in view.
  std::optional<Eigen::Vector2d> board_origin_on_ground;
  // The other views: the board's centre moved by up to these (m, uniformly) from the
  // reference's, and turned about Z by up to max_rotation_deg, until it is entirely in view.
  double max_shift_x = 0.5;
  double max_shift_y = 0.5;
  double max_rotation_deg = 30.0;
  double margin_px = 5.0;  // every corner at least this far inside the image
};

// How the ground looks, for groundcal render (render.h; the keys in datasets/README.md, section
// "appearance"). Grey levels are 0..255. Ground positions are in the road frame (fixed to the
// ground, also when the dataset's G moves with the vehicle).
// kEdge: no paint, a boundary between two surfaces at the line's offset (a curb, the asphalt's
// border): the ground beyond it, on the side away from offset 0, has the grey `far_grey`.
enum class MarkingPaint { kBright, kDark, kEdge };

// One painted line (or tape, or joint), centred on its offset; or an edge (kEdge).
struct MarkingLook {
  double width = 0.12;  // m, painted width (> 0); not used by an edge
  MarkingPaint paint = MarkingPaint::kBright;
  std::optional<double> grey;  // default: bright_grey or dark_grey of the appearance
  // An edge's: the grey of the surface beyond it (across the set's offsets, from the edge's
  // offset away from 0: increasing offsets for an offset >= 0, decreasing for one < 0), where
  // the texture goes on as on the ground. Required for an edge, refused for a marking.
  std::optional<double> far_grey;
  bool dashed = false;      // dashes along the line's direction
  double dash = 3.0;        // m, length of a dash (> 0)
  double gap = 9.0;         // m, between dashes (> 0)
  double dash_phase = 0.0;  // m, where along the line a dash starts
};

// The markings of one line set: the set's look, and the lines' own (one per offset, or none).
struct LineSetLook {
  MarkingLook look;
  std::vector<MarkingLook> lines;  // empty: every line has `look`
};

// A chessboard lying on the ground (dataset-format.md's target `chessboard`): the first inner
// corner at `origin` (road X, Y), the board's x along X and its y along -Y.
struct BoardLook {
  int columns = 9;      // inner corners per row (>= 2)
  int rows = 6;         // inner corners per column (>= 2)
  double square = 0.1;  // m (> 0)
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  double border = -1.0;  // m, white margin around the squares; < 0: one square
  double black = 25.0;
  double white = 235.0;
};

// An obstacle standing on the ground (a parked vehicle, a crate): an opaque axis-aligned box
// [x0, x1] x [y0, y1] x [0, height] in the road frame, of one grey, hiding what lies behind it.
struct BoxLook {
  double x0 = 0.0, x1 = 0.0;  // m, road X (x0 < x1)
  double y0 = 0.0, y1 = 0.0;  // m, road Y (y0 < y1)
  double height = 1.0;        // m (> 0)
  double grey = 60.0;
};

// The road bending from road X `start` on: the lines of the sets at direction 0 follow
// concentric circles of curvature `curvature` (1/m; > 0 bends towards +Y), the line at offset
// o the circle of radius 1/curvature - o, so that their spacing stays.
struct CurveLook {
  double start = 0.0;      // m, road X where the straight lines go over into the arcs
  double curvature = 0.0;  // 1/m, non-zero, |1/curvature| beyond every offset
};

enum class ImageFormat { kPng, kJpeg };

struct Appearance {
  ImageFormat format = ImageFormat::kPng;
  int jpeg_quality = 95;  // 1..100
  int supersampling = 3;  // s: s x s sub-pixels per pixel (1..16)
  double ground_grey = 100.0;
  double texture_amplitude = 8.0;  // grey levels, of the value noise fixed to the ground (>= 0)
  double texture_scale = 0.5;      // m, the noise's largest cell (> 0); two finer octaves
  double sky_grey = 200.0;
  double bright_grey = 230.0;  // default grey of bright markings
  double dark_grey = 35.0;     // default grey of dark markings
  double blur_sigma = 0.0;     // px, Gaussian (cv::GaussianBlur), 0: none (<= 20)
  double noise_sigma = 0.0;    // grey levels, seeded Gaussian per pixel (<= 100)
  // Per line set of Scenario::line_sets, by name; a set not listed has MarkingLook's defaults.
  std::map<std::string, LineSetLook> markings;
  std::optional<BoardLook> chessboard;
  std::vector<BoxLook> obstacles;
  std::optional<CurveLook> curve;
};

struct Scenario {
  std::string name;        // a label, not used by the simulation
  std::uint64_t seed = 1;  // every random number of the simulation derives from it
  CameraIntrinsics camera;
  MountOptions mount;
  std::optional<MountChange> mount_change;  // the mount stepped during the drive
  VehicleOptions vehicle;
  RoadOptions road;               // default flat
  bool lines_on_profile = false;  // lay the lines (and markers) on the road surface, not Z = 0
  DriveOptions drive;
  // The ground lines. Their true offsets are the listed ones plus a Gaussian error of
  // offset_sigma drawn once per scenario; the dataset lists the nominal ones.
  std::vector<LineSet> line_sets;
  ObservationOptions observation;
  std::optional<CheckerboardOptions> checkerboard;
  // How the ground looks, for groundcal render; simulate does not use it.
  std::optional<Appearance> appearance;

  // Throws InputError naming the scenario key (`drive.fps: must be > 0, got 0`).
  void Check() const;
  // The camera's mount at time t (s): `mount`, stepped by `mount_change` from its time on.
  MountOptions MountAt(double t) const;
};

// Strict reader of the scenario JSON (datasets/README.md): unknown keys are refused unless they
// start with "x-"; every error is an InputError "<source>: <json path>: <what>".
Scenario ReadScenario(std::istream& in, const std::string& source = "<stream>");
Scenario ReadScenarioFile(const std::string& path);

// The vehicle's state in one frame, in the road frame.
struct FrameMotion {
  double x = 0.0;            // m, X of the rear axle centre
  double y = 0.0;            // m, Y of the rear axle centre (the lateral wander)
  double heading_deg = 0.0;  // deg, the body's yaw
  double heave = 0.0;        // m, mean elevation of the four wheel contacts
  double pitch_deg = 0.0;    // deg, body pitch, nose up positive
  double roll_deg = 0.0;     // deg, body roll, left side up positive
  // Elevations of the contacts: rear-left, rear-right, front-left, front-right, m.
  std::array<double, 4> contacts{};
  // The road X of the dataset's ground-frame origin in this frame (0 with GroundFrame::kRoad).
  double ground_origin_x = 0.0;
};

// The body on the road with its rear axle centre at (x, y) and heading `heading_deg`.
FrameMotion VehicleOnRoad(const RoadProfile& road, const VehicleOptions& vehicle, double x,
                          double y, double heading_deg);
// The camera's pose in the road frame for that body (ground_origin_x is not used).
GroundFromCamera CameraInRoadFrame(const MountOptions& mount, const VehicleOptions& vehicle,
                                   const FrameMotion& motion);

struct Simulation {
  Dataset dataset;
  std::vector<FrameMotion> motion;  // per frame
  RoadProfile road;
  // Per line set: the offsets the simulated lines really have (listed + offset error).
  std::vector<std::vector<double>> true_offsets;
};

// A scenario simulated one frame at a time, for drives too long to hold in memory: the memory
// it takes does not grow with the number of frames. The frames are those of
// SimulateWithMotion, bit for bit.
//
//   FrameSimulator simulator(scenario);          // checks the scenario, simulates the board
//   write(simulator.header());                   // camera, line sets, checkerboard; no frames
//   while (simulator.HasNext()) write(simulator.Next());
class FrameSimulator {
 public:
  // Keeps a reference to `scenario`, which must outlive it. Throws InputError as
  // SimulateWithMotion does.
  explicit FrameSimulator(const Scenario& scenario);
  FrameSimulator(const FrameSimulator&) = delete;
  FrameSimulator& operator=(const FrameSimulator&) = delete;
  ~FrameSimulator();

  // The dataset without its frames: camera, camera_position.x, line sets, checkerboard session.
  const Dataset& header() const;
  const RoadProfile& road() const;
  // Per line set: the offsets the simulated lines really have (listed + offset error).
  const std::vector<std::vector<double>>& true_offsets() const;

  int frames() const;  // drive.frames
  bool HasNext() const;
  // The next frame (in order, from frame 0), and the vehicle's motion in it when `motion` is not
  // null. Throws InputError when the road moves the camera under the ground plane.
  Frame Next(FrameMotion* motion = nullptr);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Throws InputError for a bad scenario (Scenario::Check) or a checkerboard that cannot be placed.
Simulation SimulateWithMotion(const Scenario& scenario);
// The dataset alone.
Dataset Simulate(const Scenario& scenario);

}  // namespace groundcal
