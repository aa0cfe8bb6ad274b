// The simulation of a scenario, frame by frame (simulator.h). The parts live in their own files:
// scenario_reader.cc and scenario_check.cc (the scenario), vehicle.cc (the motion),
// observation_plan.cc and observation.cc (what is observed and how), checkerboard.cc (the
// session at rest), random_streams.h (the seeded streams) and road.cc (the road profile).
#include "groundcal/simulator.h"

#include <cstdio>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "checkerboard.h"
#include "groundcal/dataset.h"
#include "groundcal/road.h"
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

}  // namespace

Simulation SimulateWithMotion(const Scenario& scenario) {
  using sim::Random;
  using sim::StreamSeed;
  scenario.Check();
  const ObservationOptions& o = scenario.observation;
  const DriveOptions& drive = scenario.drive;
  const bool vehicle_frame = drive.ground_frame == GroundFrame::kVehicle;

  Simulation simulation;
  simulation.road = RoadProfile::Make(scenario.road, StreamSeed(scenario.seed, sim::kRoadStream));
  const sim::Context c{scenario, scenario.camera, scenario.camera.K(), simulation.road};

  // The true offsets: the listed ones plus an error drawn once per scenario.
  Random offset_rng(StreamSeed(scenario.seed, sim::kOffsetStream));
  std::vector<LineSet> true_sets = scenario.line_sets;
  for (LineSet& set : true_sets) {
    for (double& offset : set.offsets) offset += set.offset_sigma * offset_rng.Normal();
    simulation.true_offsets.push_back(set.offsets);
  }

  Dataset& dataset = simulation.dataset;
  dataset.camera = scenario.camera;
  dataset.line_sets = scenario.line_sets;

  const sim::ObservationPlan plan = sim::PlanObservation(scenario);
  Random rng(StreamSeed(scenario.seed, sim::kFrameStream));
  for (int i = 0; i < drive.frames; ++i) {
    FrameMotion motion = sim::DriveMotion(simulation.road, scenario.vehicle, drive, i);
    GroundFromCamera camera = CameraInRoadFrame(scenario.mount, scenario.vehicle, motion);

    // The dataset's G: in the vehicle mode its X origin follows the camera.
    if (i == 0) dataset.camera_x = vehicle_frame ? scenario.mount.x : camera.translation.x();
    if (vehicle_frame) {
      motion.ground_origin_x = camera.translation.x() - dataset.camera_x;
      camera.translation.x() = dataset.camera_x;
    }
    simulation.motion.push_back(motion);

    Frame frame;
    frame.id = FrameId(i);
    frame.time = sim::FrameTime(drive, i);
    frame.truth = camera.ToPose(/*with_x=*/true);
    sim::FrameGeometry g;
    g.pose = GroundFromCamera::FromPose(*frame.truth, dataset.camera_x);
    g.ground_origin_x = motion.ground_origin_x;

    // Per observed set: its vanishing point, then its lines (a line needs two points, or one
    // with the vanishing point).
    for (size_t k = 0; k < true_sets.size(); ++k) {
      const LineSet& set = true_sets[k];
      if (plan.lines[k].empty()) continue;
      std::optional<Eigen::Vector2d> vp;
      if (plan.vanishing_point) {
        vp = sim::ObserveVanishingPoint(c, g, set, rng);
        if (vp) frame.vanishing_points.push_back({set.name, *vp});
      }
      const size_t min_points = vp ? 1 : 2;
      for (int index : plan.lines[k]) {
        std::vector<Eigen::Vector2d> points =
            sim::ObserveLine(c, g, set, set.offsets[static_cast<size_t>(index)], rng);
        if (points.size() < min_points) continue;
        LineObservation line;
        line.set = set.name;
        line.index = index;
        line.points = std::move(points);
        frame.lines.push_back(std::move(line));
      }
    }
    sim::ObserveGroundPoints(c, g, plan.ground_places, rng, &frame);
    if (plan.lateral_known) {
      frame.lateral = frame.truth->lateral + o.lateral_sigma * rng.Normal();
    }
    dataset.frames.push_back(std::move(frame));
  }

  if (scenario.checkerboard) {
    dataset.checkerboard = sim::SimulateCheckerboardSession(c, dataset.camera_x);
  }
  return simulation;
}

Dataset Simulate(const Scenario& scenario) { return SimulateWithMotion(scenario).dataset; }

}  // namespace groundcal
