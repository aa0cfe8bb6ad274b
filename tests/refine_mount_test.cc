// The mount model on the undulating-road scenario: the static mount is recovered within its
// reported uncertainty, and the per-frame body motion makes the per-frame height far better
// than the static mount alone.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <sstream>

#include "groundcal/metrics.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "groundcal/simulator.h"
#include "test_util.h"

namespace groundcal {
namespace {

struct RoadRun {
  Result result;
  double height_rms = 0.0;
};

RoadRun RefineRoad(const Dataset& dataset, bool rigid) {
  RefineOptions options;
  options.model = RefineModel::kMount;
  options.loss = LossType::kCauchy;
  // A random walk matched to a car's body on a class C road at 10 m/s (the truth's own frame
  // to frame changes are 0.15, 0.42, 0.71 deg/sqrt(s) of yaw, pitch, roll and 10, 28 mm/sqrt(s)
  // of heave and lateral): what a user would set from the vehicle's dynamics.
  options.temporal_sigma = {0.3, 0.6, 1.0, 0.015, 0.05};
  if (rigid) {
    options.body_pitch_sigma = 0.0;
    options.body_roll_sigma = 0.0;
    options.body_heave_sigma = 0.0;
  }
  RoadRun run;
  run.result = Refine(dataset, options);
  EXPECT_EQ(run.result.summary.failed, 0);
  double sum = 0.0;
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    const double e = run.result.frames[i].pose.height - dataset.frames[i].truth->height;
    sum += e * e;
  }
  run.height_rms = std::sqrt(sum / dataset.frames.size());
  return run;
}

TEST(MountModel, UndulatingRoad) {
  const Scenario scenario =
      ReadScenarioFile(testing::SourcePath("datasets/scenarios/undulating_road.json"));
  const Dataset dataset = Simulate(scenario);
  ASSERT_EQ(dataset.frames.size(), 300u);
  const RoadRun moving = RefineRoad(dataset, /*rigid=*/false);
  const RoadRun rigid = RefineRoad(dataset, /*rigid=*/true);
  ASSERT_TRUE(moving.result.mount && moving.result.mount_sigma);
  const GroundPose& m = *moving.result.mount;
  const GroundPose& s = *moving.result.mount_sigma;
  const MountOptions& truth = scenario.mount;
  std::cout << "mount pitch " << m.pitch << " +- " << s.pitch << " (truth " << truth.pitch
            << "), roll " << m.roll << " +- " << s.roll << " (" << truth.roll << "), height "
            << m.height << " +- " << s.height << " (" << truth.height << ")\n"
            << "per-frame height error RMS: mount model " << moving.height_rms
            << " m, static mount alone " << rigid.height_rms << " m, ratio "
            << rigid.height_rms / moving.height_rms << '\n';
  EXPECT_LT(std::abs(m.pitch - truth.pitch), 3.0 * s.pitch);
  EXPECT_LT(std::abs(m.roll - truth.roll), 3.0 * s.roll);
  EXPECT_LT(std::abs(m.height - truth.height), 3.0 * s.height);
  EXPECT_GT(s.pitch, 0.0);
  EXPECT_GT(s.height, 0.0);
  EXPECT_GE(rigid.height_rms, 3.0 * moving.height_rms);
  // Heading and lateral wander have no prior by default: the mount's yaw and lateral are not
  // observable, and the result says so instead of giving a sigma.
  EXPECT_EQ(moving.result.mount_unobservable, (std::vector<std::string>{"yaw", "lateral"}));
  EXPECT_TRUE(std::isnan(s.yaw) && std::isnan(s.lateral)) << s.yaw << ", " << s.lateral;
  std::stringstream file;
  WriteResult(moving.result, file);
  EXPECT_NE(file.str().find("\"unobservable\": [\"yaw\", \"lateral\"]"), std::string::npos);
  const Result back = ReadResult(file);
  EXPECT_EQ(back.mount_unobservable, moving.result.mount_unobservable);
  EXPECT_EQ(back.mount_sigma->pitch, s.pitch);
}

// The mount's sigma from a drive is the scatter of the drive's own mean body motion, which
// passes into the mount: over 12 drives of the same road class (each its own road, wander
// phases and noise), refined with zero-mean priors on all five body components and no
// temporal prior, every component of every drive is within 3 sigma of the true mount, and the
// z-scores are of order 1 (drive_variance.h). With the priors' sigma^2 / n alone the roll,
// height and lateral were 2-3 times too small (z-scores beyond 3 in a fifth to a half of such
// drives).
TEST(MountModel, SigmaCoversTheDrivesMeanBodyMotion) {
  Scenario scenario =
      ReadScenarioFile(testing::SourcePath("datasets/scenarios/undulating_road.json"));
  RefineOptions options;
  options.model = RefineModel::kMount;
  options.loss = LossType::kCauchy;
  // The wander's RMS: the lateral wander (0.15 m over 60 m) turns the heading by up to 0.9 deg,
  // the heading wander by 0.3 deg more. A prior much tighter than the body's real motion pulls
  // the other components (with 0.3 deg and 0.15 m, the mount's pitch came out 0.04 deg off).
  options.heading_sigma = 0.7;
  options.lateral_sigma = 0.11;
  // The lines are painted to offset_sigma = 1 cm (the simulator draws them off by that much):
  // refined under the offsets' prior, so that the mount's sigma carries that too.
  options.estimate_offsets = true;
  const MountOptions truth = scenario.mount;
  double z2 = 0.0;
  int count = 0;
  std::array<double, kPoseParameterCount> per_parameter{};
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    scenario.seed = seed;
    scenario.drive.lateral_wander.phase_deg = 30.0 * seed;
    scenario.drive.heading_wander.phase_deg = 77.0 * seed;
    const Result result = Refine(Simulate(scenario), options);
    ASSERT_TRUE(result.mount && result.mount_sigma) << "seed " << seed;
    for (const PoseParameter q : kAllPoseParameters) {
      const double z = (Get(*result.mount, q) - Get(truth.Pose(), q)) / Get(*result.mount_sigma, q);
      EXPECT_LT(std::abs(z), 3.0) << "seed " << seed << " " << PoseParameterName(q);
      per_parameter[Index(q)] += z * z / 12.0;
      z2 += z * z;
      ++count;
    }
  }
  const double rms_z = std::sqrt(z2 / count);
  std::cout << "mount z-scores over 12 drives: RMS " << rms_z << " (";
  for (const PoseParameter q : kAllPoseParameters) {
    std::cout << PoseParameterName(q) << " " << std::sqrt(per_parameter[Index(q)])
              << (q == PoseParameter::kLateral ? ")\n" : ", ");
  }
  EXPECT_GT(rms_z, 0.25);
  EXPECT_LT(rms_z, 1.5);
}

}  // namespace
}  // namespace groundcal
