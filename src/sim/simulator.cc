// The simulation of a scenario, frame by frame (simulator.h: FrameSimulator, SimulateWithMotion).
// The parts live in their own files: scenario_reader.cc and scenario_check.cc (the scenario),
// vehicle.cc (the motion), observation_plan.cc and observation.cc (what is observed and how),
// checkerboard.cc (the session at rest), random_streams.h (the seeded streams) and road.cc (the
// road profile).
#include "groundcal/simulator.h"

#include <cstdio>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "checkerboard.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/road.h"
#include "json_reader.h"
#include "observation.h"
#include "observation_plan.h"
#include "random_streams.h"
#include "vehicle.h"

namespace groundcal {
namespace {

std::string FrameId(int i) {
  char id[32];
  std::snprintf(id, sizeof(id), "%06d", i);
  return id;
}

const Scenario& Checked(const Scenario& scenario) {
  scenario.Check();
  return scenario;
}

}  // namespace

struct FrameSimulator::State {
  explicit State(const Scenario& s)
      : scenario(Checked(s)),
        road(RoadProfile::Make(s.road, sim::StreamSeed(s.seed, sim::kRoadStream))),
        context{scenario, scenario.camera, scenario.camera.K(), road},
        plan(sim::PlanObservation(scenario)),
        rng(sim::StreamSeed(s.seed, sim::kFrameStream)) {}

  const Scenario& scenario;
  RoadProfile road;
  sim::Context context;
  sim::ObservationPlan plan;
  sim::Random rng;  // the frames' stream, drawn in frame order
  std::vector<LineSet> true_sets;
  std::vector<std::vector<double>> true_offsets;
  Dataset header;
  int next = 0;
};

FrameSimulator::FrameSimulator(const Scenario& scenario)
    : state_(std::make_unique<State>(scenario)) {
  State& st = *state_;
  // The true offsets: the listed ones plus an error drawn once per scenario.
  sim::Random offset_rng(sim::StreamSeed(scenario.seed, sim::kOffsetStream));
  st.true_sets = scenario.line_sets;
  for (LineSet& set : st.true_sets) {
    for (double& offset : set.offsets) offset += set.offset_sigma * offset_rng.Normal();
    st.true_offsets.push_back(set.offsets);
  }
  st.header.camera = scenario.camera;
  st.header.line_sets = scenario.line_sets;
  // The dataset's G: in the vehicle mode its X origin follows the camera, which frame 0 places.
  const FrameMotion first = sim::DriveMotion(st.road, scenario.vehicle, scenario.drive, 0);
  st.header.camera_x =
      scenario.drive.ground_frame == GroundFrame::kVehicle
          ? scenario.mount.x
          : CameraInRoadFrame(scenario.mount, scenario.vehicle, first).translation.x();
  // The dataset rules that the scenario's own checks do not hold (the camera's plausibility
  // and distortion, the offsets' separation): refused here, not when the dataset is written.
  st.header.CheckHeader("the scenario's dataset");
  // The board has random streams of its own, so simulating it first changes no frame.
  if (scenario.checkerboard) {
    st.header.checkerboard = sim::SimulateCheckerboardSession(st.context, st.header.camera_x);
  }
}

FrameSimulator::~FrameSimulator() = default;

const Dataset& FrameSimulator::header() const { return state_->header; }
const RoadProfile& FrameSimulator::road() const { return state_->road; }
const std::vector<std::vector<double>>& FrameSimulator::true_offsets() const {
  return state_->true_offsets;
}
int FrameSimulator::frames() const { return state_->scenario.drive.frames; }
bool FrameSimulator::HasNext() const { return state_->next < frames(); }

Frame FrameSimulator::Next(FrameMotion* motion_out) {
  State& st = *state_;
  if (!HasNext()) throw Error("FrameSimulator::Next: all frames were simulated");
  const int i = st.next++;
  const Scenario& scenario = st.scenario;
  const ObservationOptions& o = scenario.observation;
  const sim::Context& c = st.context;
  const double camera_x = st.header.camera_x;

  FrameMotion motion = sim::DriveMotion(st.road, scenario.vehicle, scenario.drive, i);
  const MountOptions mount = scenario.MountAt(sim::FrameTime(scenario.drive, i));
  GroundFromCamera camera = CameraInRoadFrame(mount, scenario.vehicle, motion);
  if (scenario.drive.ground_frame == GroundFrame::kVehicle) {
    motion.ground_origin_x = camera.translation.x() - camera_x;
    camera.translation.x() = camera_x;
  }
  if (motion_out != nullptr) *motion_out = motion;

  Frame frame;
  frame.id = FrameId(i);
  frame.time = sim::FrameTime(scenario.drive, i);
  frame.truth = camera.ToPose(/*with_x=*/true);
  if (!(frame.truth->height > 0.0)) {
    throw InputError("road: in frame " + std::to_string(i) + " the camera is " +
                     internal::FormatNumber(-frame.truth->height) +
                     " m under the ground plane Z = 0 of the lines: the road's profile moves "
                     "the camera down by more than its mount height");
  }
  sim::FrameGeometry g;
  g.pose = GroundFromCamera::FromPose(*frame.truth, camera_x);
  g.ground_origin_x = motion.ground_origin_x;

  // Per observed set: its vanishing point, then its lines (a line needs two points, or one with
  // the vanishing point).
  for (size_t k = 0; k < st.true_sets.size(); ++k) {
    const LineSet& set = st.true_sets[k];
    if (st.plan.lines[k].empty()) continue;
    std::optional<Eigen::Vector2d> vp;
    if (st.plan.vanishing_point) {
      vp = sim::ObserveVanishingPoint(c, g, set, st.rng);
      if (vp) frame.vanishing_points.push_back({set.name, *vp});
    }
    const size_t min_points = vp ? 1 : 2;
    for (int index : st.plan.lines[k]) {
      std::vector<Eigen::Vector2d> points =
          sim::ObserveLine(c, g, set, set.offsets[static_cast<size_t>(index)], st.rng);
      if (points.size() < min_points) continue;
      LineObservation line;
      line.set = set.name;
      line.index = index;
      line.points = std::move(points);
      frame.lines.push_back(std::move(line));
    }
  }
  sim::ObserveGroundPoints(c, g, st.plan.ground_places, st.rng, &frame);
  if (st.plan.lateral_known) {
    frame.lateral = frame.truth->lateral + o.lateral_sigma * st.rng.Normal();
  }
  return frame;
}

MountOptions Scenario::MountAt(double t) const {
  MountOptions m = mount;
  if (mount_change && t >= mount_change->time) {
    m.yaw += mount_change->yaw;
    m.pitch += mount_change->pitch;
    m.roll += mount_change->roll;
    m.height += mount_change->height;
    m.lateral += mount_change->lateral;
  }
  return m;
}

Simulation SimulateWithMotion(const Scenario& scenario) {
  FrameSimulator simulator(scenario);
  Simulation simulation;
  simulation.road = simulator.road();
  simulation.true_offsets = simulator.true_offsets();
  simulation.dataset = simulator.header();
  simulation.dataset.frames.reserve(static_cast<size_t>(simulator.frames()));
  simulation.motion.reserve(static_cast<size_t>(simulator.frames()));
  while (simulator.HasNext()) {
    FrameMotion motion;
    simulation.dataset.frames.push_back(simulator.Next(&motion));
    simulation.motion.push_back(motion);
  }
  return simulation;
}

Dataset Simulate(const Scenario& scenario) { return SimulateWithMotion(scenario).dataset; }

}  // namespace groundcal
