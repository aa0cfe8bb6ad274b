// Tests of the simulator: determinism, body motion against the road and against hand
// computations, exactness of the synthetic observations, the paper's situations a..e, the
// checkerboard session, and the example datasets. The road profiles are tested in road_test.cc,
// the scenario reader in simulator_scenario_test.cc.
#include "groundcal/simulator.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/pose.h"
#include "groundcal/projection.h"
#include "groundcal/road.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::SourcePath;

Scenario LoadScenario(const std::string& name) {
  return ReadScenarioFile(SourcePath("datasets/scenarios/" + name + ".json"));
}

std::string Serialize(const Dataset& dataset) {
  std::ostringstream out;
  WriteDataset(dataset, out);
  return out.str();
}

double Rms(const std::vector<double>& values) {
  double sum = 0.0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / static_cast<double>(values.size()));
}

// Scenario with every source of randomness and of model error switched off.
Scenario NoiseFree(Scenario s) {
  s.observation.sigma_px = 0.0;
  s.observation.outlier_fraction = 0.0;
  s.observation.pixel_decimals.reset();
  s.observation.lateral_sigma = 0.0;
  s.lines_on_profile = false;
  for (LineSet& set : s.line_sets) set.offset_sigma = 0.0;
  if (s.checkerboard) s.checkerboard->sigma_px = 0.0;
  return s;
}

// Independent of the simulator's own code: Rz(psi) Ry(-pitch) Rx(roll) from Eigen's angle-axis.
Eigen::Matrix3d BodyRotation(double heading_deg, double pitch_deg, double roll_deg) {
  return (Eigen::AngleAxisd(heading_deg * kDegToRad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-pitch_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_deg * kDegToRad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// ---- determinism -----------------------------------------------------------------------------

TEST(SimulatorTest, SameScenarioAndSeedGiveTheSameBytes) {
  for (const std::string name : {"paper_track", "undulating_road", "floor_grid"}) {
    Scenario s = LoadScenario(name);
    s.drive.frames = std::min(s.drive.frames, 40);
    const std::string first = Serialize(Simulate(s));
    const std::string second = Serialize(Simulate(s));
    EXPECT_EQ(first, second) << name;
    EXPECT_GT(first.size(), 1000u) << name;
  }
}

TEST(SimulatorTest, AnotherSeedGivesOtherBytes) {
  for (const std::string name : {"paper_track", "undulating_road"}) {
    Scenario s = LoadScenario(name);
    s.drive.frames = 20;
    const std::string first = Serialize(Simulate(s));
    s.seed += 1;
    EXPECT_NE(first, Serialize(Simulate(s))) << name;
  }
  // The road alone depends on the seed too.
  RoadOptions road;
  road.type = RoadType::kIso8608;
  const RoadProfile a = RoadProfile::Make(road, 1), b = RoadProfile::Make(road, 2);
  EXPECT_NE(a.Elevation(Track::kLeft, 12.3), b.Elevation(Track::kLeft, 12.3));
}

// ---- body motion -----------------------------------------------------------------------------

TEST(SimulatorTest, FlatRoadHasNoBodyMotionAndTruthIsTheMount) {
  const Scenario s = LoadScenario("paper_track");
  const Simulation sim = SimulateWithMotion(s);
  ASSERT_EQ(sim.motion.size(), static_cast<size_t>(s.drive.frames));
  ASSERT_EQ(sim.dataset.frames.size(), static_cast<size_t>(s.drive.frames));
  for (size_t i = 0; i < sim.motion.size(); ++i) {
    const FrameMotion& m = sim.motion[i];
    EXPECT_EQ(m.heave, 0.0);
    EXPECT_EQ(m.pitch_deg, 0.0);
    EXPECT_EQ(m.roll_deg, 0.0);
    EXPECT_DOUBLE_EQ(m.x, s.drive.start_x + s.drive.speed * static_cast<double>(i) / s.drive.fps);
    const GroundPose& truth = *sim.dataset.frames[i].truth;
    // Only the trigonometric round trip of the angles separates them.
    EXPECT_NEAR(truth.yaw, s.mount.yaw, 1e-12);
    EXPECT_NEAR(truth.pitch, s.mount.pitch, 1e-12);
    EXPECT_NEAR(truth.roll, s.mount.roll, 1e-12);
    EXPECT_EQ(truth.height, s.mount.height);
    EXPECT_EQ(truth.lateral, s.mount.lateral);
    ASSERT_TRUE(truth.x.has_value());
    EXPECT_EQ(*truth.x, s.mount.x);
  }
  EXPECT_EQ(sim.dataset.camera_x, s.mount.x);
}

TEST(SimulatorTest, UndulatingRoadBodyMotionFollowsTheProfile) {
  const Scenario s = LoadScenario("undulating_road");
  ASSERT_EQ(s.road.type, RoadType::kIso8608);
  const Simulation sim = SimulateWithMotion(s);
  const double wheelbase = s.vehicle.wheelbase, track = s.vehicle.track;
  std::vector<double> heave, pitch, roll, expected_heave, expected_pitch, expected_roll;
  for (size_t i = 0; i < sim.motion.size(); ++i) {
    const FrameMotion& m = sim.motion[i];
    // The four contacts, recomputed from the road profile.
    const double psi = m.heading_deg * kDegToRad;
    const Eigen::Vector2d f(std::cos(psi), std::sin(psi)), l(-std::sin(psi), std::cos(psi));
    const Eigen::Vector2d rear(m.x, m.y);
    const Eigen::Vector2d wheels[4] = {rear + 0.5 * track * l, rear - 0.5 * track * l,
                                       rear + wheelbase * f + 0.5 * track * l,
                                       rear + wheelbase * f - 0.5 * track * l};
    double z[4];
    for (int k = 0; k < 4; ++k) {
      z[k] = SurfaceElevation(sim.road, track, wheels[k].x(), wheels[k].y());
      EXPECT_EQ(z[k], m.contacts[static_cast<size_t>(k)]);
    }
    expected_heave.push_back((z[0] + z[1] + z[2] + z[3]) / 4.0);
    const double p = std::atan(((z[2] + z[3]) - (z[0] + z[1])) / (2.0 * wheelbase));
    expected_pitch.push_back(p * kRadToDeg);
    expected_roll.push_back(
        std::atan(((z[0] + z[2]) - (z[1] + z[3])) / (2.0 * track) * std::cos(p)) * kRadToDeg);
    heave.push_back(m.heave);
    pitch.push_back(m.pitch_deg);
    roll.push_back(m.roll_deg);

    // The truth is the body pose composed with the mount.
    const GroundPose& truth = *sim.dataset.frames[i].truth;
    const GroundFromCamera mount = GroundFromCamera::FromPose(s.mount.Pose());
    const Eigen::Matrix3d body = BodyRotation(m.heading_deg, m.pitch_deg, m.roll_deg);
    const Eigen::Vector3d centre(m.x + 0.5 * wheelbase * f.x(), m.y + 0.5 * wheelbase * f.y(),
                                 m.heave);
    const Eigen::Vector3d origin = centre - body * Eigen::Vector3d(0.5 * wheelbase, 0, 0);
    const Eigen::Vector3d camera = origin + body * mount.translation;
    const GroundFromCamera actual = GroundFromCamera::FromPose(truth, sim.dataset.camera_x);
    EXPECT_TRUE(testing::MatrixNear(actual.rotation, body * mount.rotation, 1e-13));
    EXPECT_NEAR(truth.height, camera.z(), 1e-12);
    EXPECT_NEAR(truth.lateral, camera.y(), 1e-12);
    // G follows the vehicle: the camera is at camera_position.x, the origin at the recorded X.
    EXPECT_NEAR(m.ground_origin_x + *truth.x, camera.x(), 1e-9);
  }
  // Heave = the mean of the four contacts, pitch and roll the slopes of their plane.
  EXPECT_NEAR(Rms(heave), Rms(expected_heave), 1e-12 * Rms(expected_heave));
  EXPECT_NEAR(Rms(pitch), Rms(expected_pitch), 1e-12 * Rms(expected_pitch));
  EXPECT_NEAR(Rms(roll), Rms(expected_roll), 1e-12 * Rms(expected_roll));
  // A class C road moves a car body by millimetres and tenths of a degree; a broken profile
  // (flat, or metres of amplitude) fails these broad bounds.
  EXPECT_GT(Rms(heave), 1e-3);
  EXPECT_LT(Rms(heave), 0.1);
  EXPECT_GT(Rms(pitch), 0.01);
  EXPECT_LT(Rms(pitch), 2.0);
  EXPECT_GT(Rms(roll), 0.01);
  EXPECT_LT(Rms(roll), 3.0);
  // The drive sampled the profile it was given: the profile's RMS along the driven 100 m is of
  // the order of the PSD's. (Loose: over 100 m the 91 m wavelengths that carry most of the
  // variance are sampled about once; the exact check over a full period is in RoadTest.)
  std::vector<double> left;
  for (const FrameMotion& m : sim.motion) left.push_back(sim.road.Elevation(Track::kLeft, m.x));
  const double theory = Iso8608Rms('C', s.road.band_min, s.road.band_max);
  EXPECT_GT(Rms(left), theory / 5.0);
  EXPECT_LT(Rms(left), theory * 5.0);
}

TEST(SimulatorTest, BodyMotionRmsMatchesWhatThePsdImplies) {
  // Over one period of the profile (sampled at M > 2 k_max points, as in
  // IsoProfileRmsMatchesThePsd in road_test.cc) the harmonics are orthogonal, and with
  // beta_k = 2 pi n_k W the body motion of a vehicle on two tracks of equal amplitudes A_k has
  // the variances
  //   heave = mean of the 4 contacts:          (R(0) + R(W)) / 4   (1 + rho+)
  //   pitch slope = (dz_left + dz_right) / 2W:  (R(0) - R(W)) / W^2 (1 + rho-)
  //   roll slope = (sum_left - sum_right) / 2T: (R(0) + R(W)) / T^2 (1 - rho+)
  // with R the covariance of one track and rho+- = sum_k v_k cos(phi_Lk - phi_Rk) the cross term
  // of the two tracks, v_k = A_k^2 (1 +- cos beta_k) / sum of those. With independent uniform
  // phases rho has mean 0 and variance sum_k v_k^2 / 2, computed below from the PSD alone; the
  // mean over the seeds must lie within 5 of its standard deviations. (The slopes are read back
  // exactly from the angles, so atan adds nothing.)
  RoadOptions options;
  options.type = RoadType::kIso8608;
  options.iso_class = 'D';
  options.band_min = 0.05;
  options.band_max = 1.0;
  options.length = 200.0;  // 191 harmonics: 512 samples per period resolve them
  VehicleOptions vehicle;
  const double W = vehicle.wheelbase, T = vehicle.track;
  const int samples = 512, seeds = 64;

  // The spread of rho from the harmonic amplitudes (road.h: A_k^2 / 2 = the PSD's bin integral).
  const double dn = 1.0 / options.length;
  double sum_plus = 0.0, sum_plus2 = 0.0, sum_minus = 0.0, sum_minus2 = 0.0;
  for (int k = 10; k <= 200; ++k) {
    const double lo = std::max(options.band_min, (k - 0.5) * dn);
    const double hi = std::min(options.band_max, (k + 0.5) * dn);
    const double a2 = 2.0 * std::pow(Iso8608Rms('D', lo, hi), 2);
    const double beta = 2.0 * kPi * k * dn * W;
    sum_plus += a2 * (1.0 + std::cos(beta));
    sum_plus2 += std::pow(a2 * (1.0 + std::cos(beta)), 2);
    sum_minus += a2 * (1.0 - std::cos(beta));
    sum_minus2 += std::pow(a2 * (1.0 - std::cos(beta)), 2);
  }
  const double sigma_plus = std::sqrt(sum_plus2 / (sum_plus * sum_plus) / 2.0 / seeds);
  const double sigma_minus = std::sqrt(sum_minus2 / (sum_minus * sum_minus) / 2.0 / seeds);
  EXPECT_LT(sigma_plus, 0.03);  // 64 seeds make the check sharp
  EXPECT_LT(sigma_minus, 0.03);

  double heave = 0.0, pitch = 0.0, roll = 0.0, theory_heave = 0.0, theory_pitch = 0.0,
         theory_roll = 0.0;
  for (int seed = 0; seed < seeds; ++seed) {
    const RoadProfile road = RoadProfile::Make(options, static_cast<std::uint64_t>(seed));
    for (int j = 0; j < samples; ++j) {
      const FrameMotion m = VehicleOnRoad(road, vehicle, options.length * j / samples, 0.0, 0.0);
      heave += m.heave * m.heave;
      pitch += std::pow(std::tan(m.pitch_deg * kDegToRad), 2);
      roll += std::pow(std::tan(m.roll_deg * kDegToRad) / std::cos(m.pitch_deg * kDegToRad), 2);
    }
    const double r0 = road.Covariance(Track::kLeft, 0.0), rw = road.Covariance(Track::kLeft, W);
    EXPECT_NEAR(r0, std::pow(Iso8608Rms('D', 0.05, 1.0), 2), 1e-12 * r0);
    EXPECT_NEAR(r0 + rw, sum_plus / 2.0, 1e-12 * r0);
    theory_heave += (r0 + rw) / 4.0;
    theory_pitch += (r0 - rw) / (W * W);
    theory_roll += (r0 + rw) / (T * T);
  }
  heave /= samples;
  pitch /= samples;
  roll /= samples;
  EXPECT_NEAR(heave / theory_heave, 1.0, 5.0 * sigma_plus);
  EXPECT_NEAR(pitch / theory_pitch, 1.0, 5.0 * sigma_minus);
  EXPECT_NEAR(roll / theory_roll, 1.0, 5.0 * sigma_plus);
  // Heave and roll share rho+ with opposite signs: exactly for the harmonic sum sampled on a
  // period's grid; the front wheels lie between the profile's grid points, where its cubic
  // interpolation is within ~1e-5 of the RMS (road_test), so to 1e-4.
  EXPECT_NEAR(heave / theory_heave - 1.0, 1.0 - roll / theory_roll, 1e-4);
}

// A flat-road scenario with a car, for the sinusoid tests.
Scenario CarScenario() {
  Scenario s = NoiseFree(LoadScenario("undulating_road"));
  s.mount.yaw = 0.0;
  s.mount.roll = 0.0;
  s.drive.lateral_wander.amplitude = 0.0;
  s.drive.heading_wander.amplitude = 0.0;
  s.checkerboard.reset();
  return s;
}

TEST(SimulatorTest, SinusoidUnderBothTracksGivesTheHandComputedPitch) {
  // z = A sin(2 pi x / lambda) with lambda = 2 W: the front wheels are half a wavelength ahead,
  // z_front - z_rear = -2 A sin(2 pi x / lambda), so the body pitches by atan(2 A / W) at most,
  // the mean of the contacts cancels (no heave) and both sides are equal (no roll).
  Scenario s = CarScenario();
  const double A = 0.03, W = s.vehicle.wheelbase, lambda = 2.0 * W;
  s.road.type = RoadType::kSinusoids;
  s.road.sinusoids = {Sinusoid{A, lambda, 0.0, TrackSelection::kBoth}};
  s.drive.fps = 10.0;
  s.drive.speed = lambda / 8.0 * s.drive.fps;  // eight frames per wavelength: hits the peaks
  s.drive.frames = 17;
  const Simulation sim = SimulateWithMotion(s);
  double max_pitch = 0.0;
  for (size_t i = 0; i < sim.motion.size(); ++i) {
    const FrameMotion& m = sim.motion[i];
    const double expected = std::atan(-2.0 * A * std::sin(2.0 * kPi * m.x / lambda) / W);
    EXPECT_NEAR(m.pitch_deg * kDegToRad, expected, 1e-12);
    EXPECT_NEAR(m.heave, 0.0, 1e-15);
    EXPECT_NEAR(m.roll_deg, 0.0, 1e-12);
    max_pitch = std::max(max_pitch, std::abs(m.pitch_deg));
    // With the mount's yaw and roll zero the pitches add; the camera rises by the lever arm.
    const GroundPose& truth = *sim.dataset.frames[i].truth;
    EXPECT_NEAR(truth.pitch, s.mount.pitch + m.pitch_deg, 1e-11);
    EXPECT_NEAR(truth.yaw, 0.0, 1e-11);
    EXPECT_NEAR(truth.roll, 0.0, 1e-11);
    const double p = m.pitch_deg * kDegToRad;
    // Body origin at height -sin(p) W/2 below the centre (heave 0), camera at (x, lateral, h)
    // of the mount in the body frame.
    const double height =
        -std::sin(p) * W / 2.0 + std::sin(p) * s.mount.x + std::cos(p) * s.mount.height;
    EXPECT_NEAR(truth.height, height, 1e-12);
  }
  EXPECT_NEAR(max_pitch, std::atan(2.0 * A / W) * kRadToDeg, 1e-10);
}

TEST(SimulatorTest, OppositeSinusoidsGiveTheHandComputedRoll) {
  // z_left = A sin(2 pi x / W), z_right = -z_left: front and rear contacts of a side are one
  // wavelength apart (equal), so there is no pitch and no heave, and the slope across is
  // 2 A sin / T: the body rolls by atan(2 A / T) at most, left side up when z_left > 0.
  Scenario s = CarScenario();
  const double A = 0.02, W = s.vehicle.wheelbase, T = s.vehicle.track;
  s.road.type = RoadType::kSinusoids;
  s.road.sinusoids = {Sinusoid{A, W, 0.0, TrackSelection::kLeft},
                      Sinusoid{A, W, 180.0, TrackSelection::kRight}};
  s.drive.fps = 10.0;
  s.drive.speed = W / 8.0 * s.drive.fps;
  s.drive.frames = 9;
  const Simulation sim = SimulateWithMotion(s);
  double max_roll = 0.0;
  for (size_t i = 0; i < sim.motion.size(); ++i) {
    const FrameMotion& m = sim.motion[i];
    const double zl = A * std::sin(2.0 * kPi * m.x / W);
    EXPECT_NEAR(m.roll_deg * kDegToRad, std::atan(2.0 * zl / T), 1e-12);
    EXPECT_NEAR(m.pitch_deg, 0.0, 1e-12);
    EXPECT_NEAR(m.heave, 0.0, 1e-15);
    max_roll = std::max(max_roll, std::abs(m.roll_deg));
    // The camera: Rx(roll) of the body after the mount's Ry(-pitch) (its yaw and roll are 0).
    // M = Rx(r) Ry(-p) has M[2][0] = cos r sin p, M[2][1] = sin r, M[2][2] = cos r cos p,
    // M[1][0] = -sin r sin p, M[0][0] = cos p; read back as geometry.md says.
    const GroundPose& truth = *sim.dataset.frames[i].truth;
    const double r = m.roll_deg * kDegToRad, p = s.mount.pitch * kDegToRad;
    EXPECT_NEAR(truth.roll * kDegToRad, std::atan2(std::sin(r), std::cos(r) * std::cos(p)), 1e-13);
    EXPECT_NEAR(truth.pitch * kDegToRad, std::asin(std::cos(r) * std::sin(p)), 1e-13);
    EXPECT_NEAR(truth.yaw * kDegToRad, std::atan2(-std::sin(r) * std::sin(p), std::cos(p)), 1e-13);
  }
  EXPECT_NEAR(max_roll, std::atan(2.0 * A / T) * kRadToDeg, 1e-10);
}

// ---- observations ----------------------------------------------------------------------------

// The distance (px) of every line point from the image of its line through the truth pose at the
// offsets `offsets` (per set, per line); the points undistorted first with `undistort`.
std::vector<double> DistancesToTruthLines(const Dataset& dataset,
                                          const std::vector<std::vector<double>>& offsets,
                                          bool undistort) {
  const Eigen::Matrix3d K = dataset.camera.K();
  std::vector<double> distances;
  for (const Frame& frame : dataset.frames) {
    const GroundFromCamera pose = GroundFromCamera::FromPose(*frame.truth, dataset.camera_x);
    for (const LineObservation& line : frame.lines) {
      const LineSet* set = dataset.FindLineSet(line.set);
      EXPECT_NE(set, nullptr) << line.set;
      if (set == nullptr) continue;
      const size_t s = static_cast<size_t>(set - dataset.line_sets.data());
      const Eigen::Vector3d image =
          ImageOfGroundLine(K, pose, set->Direction(), offsets[s][static_cast<size_t>(line.index)]);
      for (const Eigen::Vector2d& raw : line.points) {
        const Eigen::Vector2d p = undistort ? UndistortPixel(dataset.camera, raw) : raw;
        distances.push_back(std::abs(SignedDistanceToLine(image, p)));
      }
    }
  }
  return distances;
}

// Every line point, undistorted, against the image of its line through the truth pose; the
// vanishing points and ground points likewise.
void ExpectPointsOnTruthLines(const Dataset& dataset,
                              const std::vector<std::vector<double>>& offsets,
                              double tolerance_px) {
  const std::vector<double> distances = DistancesToTruthLines(dataset, offsets, true);
  ASSERT_GT(distances.size(), 100u);
  EXPECT_LE(*std::max_element(distances.begin(), distances.end()), tolerance_px);
  const Eigen::Matrix3d K = dataset.camera.K();
  for (const Frame& frame : dataset.frames) {
    const GroundFromCamera pose = GroundFromCamera::FromPose(*frame.truth, dataset.camera_x);
    for (const VanishingPointObservation& vp : frame.vanishing_points) {
      const Eigen::Vector3d v = VanishingPoint(K, pose, dataset.FindLineSet(vp.set)->Direction());
      const Eigen::Vector2d ideal = UndistortPixel(dataset.camera, vp.point);
      EXPECT_LE((ideal - v.head<2>() / v.z()).norm(), tolerance_px) << "frame " << frame.id;
    }
    for (const GroundPointObservation& g : frame.ground_points) {
      const auto expected = ProjectGroundPoint(K, pose, g.ground);
      ASSERT_TRUE(expected.has_value());
      EXPECT_LE((UndistortPixel(dataset.camera, g.pixel) - *expected).norm(), tolerance_px);
    }
  }
}

TEST(SimulatorTest, NoiseFreePointsLieOnTheTruthPoseLines) {
  for (const std::string name : {"undulating_road", "floor_grid", "paper_track"}) {
    SCOPED_TRACE(name);
    Scenario s = NoiseFree(LoadScenario(name));
    s.drive.frames = std::min(s.drive.frames, 30);
    s.observation.markers = {{4.0, 0.5}, {8.0, -0.5}};
    const Simulation sim = SimulateWithMotion(s);
    ExpectPointsOnTruthLines(sim.dataset, sim.true_offsets, 1e-9);
    // The same after writing and reading the file.
    std::istringstream in(Serialize(sim.dataset));
    ExpectPointsOnTruthLines(ReadDataset(in, name), sim.true_offsets, 1e-9);
  }
  // Situation a's vanishing points too.
  Scenario s = NoiseFree(LoadScenario("undulating_road"));
  s.drive.frames = 10;
  s.observation.situation = Situation::kA;
  const Simulation sim = SimulateWithMotion(s);
  EXPECT_EQ(sim.dataset.frames[3].vanishing_points.size(), 1u);
  ExpectPointsOnTruthLines(sim.dataset, sim.true_offsets, 1e-9);
}

TEST(SimulatorTest, LinesOnTheProfileLeaveTheFlatGroundModel) {
  Scenario s = NoiseFree(LoadScenario("undulating_road"));
  s.drive.frames = 20;
  s.lines_on_profile = true;
  const Simulation sim = SimulateWithMotion(s);
  const std::vector<double> distances = DistancesToTruthLines(sim.dataset, sim.true_offsets, true);
  const double worst = *std::max_element(distances.begin(), distances.end());
  // Centimetres of road elevation under lines seen from a few metres: a visible model error,
  // but not a gross one.
  EXPECT_GT(worst, 0.05);
  EXPECT_LT(worst, 50.0);
}

TEST(SimulatorTest, OutliersAreDisplacedByTheConfiguredSize) {
  Scenario s = NoiseFree(LoadScenario("paper_track"));
  s.drive.frames = 5;
  s.observation.outlier_fraction = 1.0;
  s.observation.outlier_min_px = 20.0;
  s.observation.outlier_max_px = 30.0;
  const Simulation sim = SimulateWithMotion(s);
  // No distortion here: the displacement is in the raw pixels.
  const std::vector<double> distances = DistancesToTruthLines(sim.dataset, sim.true_offsets, false);
  for (double d : distances) {
    EXPECT_GE(d, 20.0 - 1e-9);
    EXPECT_LE(d, 30.0 + 1e-9);
  }
  EXPECT_GT(distances.size(), 50u);
}

TEST(SimulatorTest, SituationsProduceTheDocumentedObservations) {
  Scenario base = NoiseFree(LoadScenario("paper_track"));
  base.drive.frames = 3;
  base.observation.markers.clear();
  base.checkerboard.reset();
  const auto run = [&](Situation situation, std::optional<bool> vanishing_point = std::nullopt) {
    Scenario s = base;
    s.observation.situation = situation;
    s.observation.vanishing_point = vanishing_point;
    return Simulate(s);
  };
  const auto indices = [](const Frame& frame) {
    std::vector<int> v;
    for (const LineObservation& line : frame.lines) v.push_back(line.index);
    return v;
  };
  {
    const Dataset a = run(Situation::kA);
    for (const Frame& f : a.frames) {
      EXPECT_EQ(indices(f), (std::vector<int>{0, 1, 2}));
      ASSERT_EQ(f.vanishing_points.size(), 1u);
      EXPECT_EQ(f.vanishing_points[0].set, "track");
      EXPECT_FALSE(f.lateral.has_value());
      EXPECT_TRUE(f.ground_points.empty());
    }
  }
  {
    const Dataset b = run(Situation::kB);
    for (const Frame& f : b.frames) {
      EXPECT_EQ(indices(f), (std::vector<int>{0, 1, 2}));
      EXPECT_TRUE(f.vanishing_points.empty());
      EXPECT_FALSE(f.lateral.has_value());
      for (const LineObservation& line : f.lines) EXPECT_GE(line.points.size(), 2u);
    }
    // The override adds the vanishing point to situation b.
    EXPECT_EQ(run(Situation::kB, true).frames[0].vanishing_points.size(), 1u);
  }
  {
    // Two lines: those nearest the camera (lateral 0.3: Y = 0 and Y = 1.22), lateral known.
    const Dataset c = run(Situation::kC);
    for (const Frame& f : c.frames) {
      EXPECT_EQ(indices(f), (std::vector<int>{1, 2}));
      EXPECT_EQ(f.vanishing_points.size(), 1u);
      ASSERT_TRUE(f.lateral.has_value());
      EXPECT_EQ(*f.lateral, f.truth->lateral);
    }
    const Dataset d = run(Situation::kD);
    for (const Frame& f : d.frames) {
      EXPECT_EQ(indices(f), (std::vector<int>{1, 2}));
      EXPECT_TRUE(f.vanishing_points.empty());
      ASSERT_TRUE(f.lateral.has_value());
      EXPECT_EQ(*f.lateral, f.truth->lateral);
    }
    // The override removes the vanishing point from situation c.
    EXPECT_TRUE(run(Situation::kC, false).frames[0].vanishing_points.empty());
  }
  {
    // No lines; the double rectangle C..H: 3 and 6 m ahead on each of Y = -1.22, 0, 1.22.
    const Dataset e = run(Situation::kE);
    for (const Frame& f : e.frames) {
      EXPECT_TRUE(f.lines.empty());
      EXPECT_TRUE(f.vanishing_points.empty());
      EXPECT_FALSE(f.lateral.has_value());
      ASSERT_EQ(f.ground_points.size(), 6u);
      const double x = e.camera_x;
      const double expected[6][2] = {{x + 3, -1.22}, {x + 6, -1.22}, {x + 3, 0.0},
                                     {x + 6, 0.0},   {x + 3, 1.22},  {x + 6, 1.22}};
      for (int k = 0; k < 6; ++k) {
        EXPECT_EQ(f.ground_points[static_cast<size_t>(k)].ground,
                  Eigen::Vector2d(expected[k][0], expected[k][1]));
      }
    }
    // It is a valid dataset, lines and all.
    std::istringstream in(Serialize(e));
    EXPECT_NO_THROW(ReadDataset(in, "situation e"));
  }
  {
    // Situation a with one point per line.
    Scenario s = base;
    s.observation.situation = Situation::kA;
    s.observation.points_per_line = 1;
    const Dataset a1 = Simulate(s);
    for (const Frame& f : a1.frames) {
      ASSERT_EQ(f.lines.size(), 3u);
      for (const LineObservation& line : f.lines) EXPECT_EQ(line.points.size(), 1u);
    }
  }
}

TEST(SimulatorTest, ClosedFormRecoversTheTruthInEverySituation) {
  Scenario base = NoiseFree(LoadScenario("paper_track"));
  base.drive.frames = 2;
  base.observation.markers.clear();
  base.checkerboard.reset();
  for (const Situation situation :
       {Situation::kA, Situation::kB, Situation::kC, Situation::kD, Situation::kE}) {
    SCOPED_TRACE(SituationName(situation));
    Scenario s = base;
    s.observation.situation = situation;
    const Dataset dataset = Simulate(s);
    ClosedFormOptions options;
    options.situation = situation;
    for (const Frame& frame : dataset.frames) {
      const GroundPose pose = SolveFrame(dataset, frame, options).Pose();
      const testing::PoseDiff diff = testing::MaxDifference(pose, *frame.truth);
      EXPECT_LT(diff.angle_deg, 1e-7);
      EXPECT_LT(diff.length_m, 1e-8);
    }
  }
}

TEST(SimulatorTest, ClosedFormRecoversTheTruthOnTheFloorGrid) {
  // Two line sets (0 and 90 deg) in the road frame: X is observed too.
  Scenario s = NoiseFree(LoadScenario("floor_grid"));
  s.drive.frames = 5;
  const Dataset dataset = Simulate(s);
  for (const Frame& frame : dataset.frames) {
    const ClosedFormSolution solution = SolveFrame(dataset, frame);
    ASSERT_TRUE(solution.x_observed);
    const GroundPose pose = solution.Pose();
    const testing::PoseDiff diff = testing::MaxDifference(pose, *frame.truth);
    EXPECT_LT(diff.angle_deg, 1e-7);
    EXPECT_LT(diff.length_m, 1e-8);
    EXPECT_NEAR(*pose.x, *frame.truth->x, 1e-8);
  }
}

TEST(SimulatorTest, CheckerboardCornersFollowTheBoardConvention) {
  const Scenario s = NoiseFree(LoadScenario("undulating_road"));
  Scenario short_drive = s;
  short_drive.drive.frames = 1;
  const Dataset dataset = Simulate(short_drive);
  ASSERT_TRUE(dataset.checkerboard.has_value());
  const Checkerboard& board = *dataset.checkerboard;
  EXPECT_EQ(board.columns, 9);
  EXPECT_EQ(board.rows, 6);
  EXPECT_EQ(board.reference_view, 0);
  ASSERT_EQ(board.views.size(), 20u);
  for (const auto& view : board.views) {
    ASSERT_EQ(view.size(), 54u);
    for (const Eigen::Vector2d& p : view) {
      EXPECT_GE(p.x(), 0.0);
      EXPECT_LE(p.x(), dataset.camera.width - 1.0);
      EXPECT_GE(p.y(), 0.0);
      EXPECT_LE(p.y(), dataset.camera.height - 1.0);
    }
  }
  // The reference view seen as OpenCV would: board points (c sq, r sq, 0) through the
  // camera-from-board extrinsics of the mount pose (the vehicle at rest, flat ground) and
  // cv::projectPoints with the distortion.
  GroundPose mount = s.mount.Pose();
  mount.x = dataset.camera_x;
  const OpenCvExtrinsics e =
      ToBoardOnGround(GroundFromCamera::FromPose(mount), board.board_origin_on_ground);
  std::vector<cv::Point3d> object;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.columns; ++c)
      object.emplace_back(c * board.square, r * board.square, 0);
  }
  std::vector<cv::Point2d> projected;
  cv::Mat K(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) K.at<double>(i, j) = dataset.camera.K()(i, j);
  }
  cv::projectPoints(object, cv::Vec3d(e.rvec.x(), e.rvec.y(), e.rvec.z()),
                    cv::Vec3d(e.tvec.x(), e.tvec.y(), e.tvec.z()), K,
                    cv::Mat(dataset.camera.distortion), projected);
  for (size_t k = 0; k < projected.size(); ++k) {
    EXPECT_NEAR(projected[k].x, board.views[0][k].x(), 1e-9);
    EXPECT_NEAR(projected[k].y, board.views[0][k].y(), 1e-9);
  }
  // The other views are other placements.
  EXPECT_GT((board.views[1][0] - board.views[0][0]).norm(), 1.0);
}

// ---- the examples ----------------------------------------------------------------------------

// datasets/examples/<name>.json is Simulate of datasets/scenarios/<name>.json. Regenerate them
// with GROUNDCAL_REGENERATE_EXAMPLES=1 (see datasets/README.md).
TEST(ExamplesTest, ExampleDatasetsAreValidAndUpToDate) {
  const bool regenerate = std::getenv("GROUNDCAL_REGENERATE_EXAMPLES") != nullptr;
  size_t total = 0;
  for (const std::string name : {"paper_track", "undulating_road", "floor_grid"}) {
    SCOPED_TRACE(name);
    const std::string text = Serialize(Simulate(LoadScenario(name)));
    total += text.size();
    std::istringstream in(text);
    EXPECT_NO_THROW(ReadDataset(in, name));
    const std::string path = SourcePath("datasets/examples/" + name + ".json");
    if (regenerate) {
      std::ofstream out(path, std::ios::binary);
      out << text;
      ASSERT_TRUE(out.good()) << path;
      continue;
    }
    std::ifstream file(path, std::ios::binary);
    ASSERT_TRUE(file.good()) << path << " is missing; regenerate the examples (datasets/README.md)";
    std::ostringstream stored;
    stored << file.rdbuf();
    EXPECT_TRUE(stored.str() == text)
        << path << " is not what the simulator makes of its scenario now; regenerate the "
        << "examples (datasets/README.md)";
  }
  EXPECT_LT(total, 600u * 1024u);  // the examples stay small (a few hundred kB)
}

}  // namespace
}  // namespace groundcal
