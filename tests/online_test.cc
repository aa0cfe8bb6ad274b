// The online calibrator (online.h): agreement with the batch mount model on one drive, the change
// test on a remount, the state's reasons, the frames it does not use, its options.
#include "groundcal/online.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "groundcal/error.h"
#include "groundcal/refine.h"
#include "groundcal/simulator.h"
#include "test_util.h"

namespace groundcal {
namespace {

// undulating_road.json (class C road, 2 % outliers) without its checkerboard, at `fps`.
Scenario Road(double fps, int frames, std::uint64_t seed = 8608) {
  Scenario s = ReadScenarioFile(testing::SourcePath("datasets/scenarios/undulating_road.json"));
  s.checkerboard.reset();
  s.drive.fps = fps;
  s.drive.frames = frames;
  s.seed = seed;
  return s;
}

OnlineOptions Huber() {
  OnlineOptions o;
  o.refine.loss = LossType::kHuber;
  return o;
}

std::vector<OnlineEstimate> Track(const Dataset& d, const OnlineOptions& o) {
  OnlineCalibrator calibrator(d, o);
  std::vector<OnlineEstimate> out;
  for (const Frame& f : d.frames) out.push_back(calibrator.Update(f));
  return out;
}

// Over the whole undulating_road drive the online mount at the last frame agrees with the batch
// mount model on the same frames and options within 0.3 of the batch's sigma, every component,
// and its per-frame height (each frame's estimate when it arrived) is within 1.3 times the
// batch's RMS error.
TEST(OnlineCalibrator, AgreesWithTheBatchMountModelOverTheDrive) {
  const Scenario s =
      ReadScenarioFile(testing::SourcePath("datasets/scenarios/undulating_road.json"));
  const Dataset d = Simulate(s);
  const OnlineOptions o = Huber();
  const std::vector<OnlineEstimate> online = Track(d, o);
  RefineOptions batch_options = o.refine;  // the online priors, the batch's own solver
  batch_options.max_iterations = RefineOptions{}.max_iterations;
  const Result batch = Refine(d, batch_options);
  ASSERT_TRUE(batch.mount && batch.mount_sigma);
  const OnlineEstimate& last = online.back();
  ASSERT_TRUE(last.mount && last.mount_sigma);
  for (const PoseParameter q : kAllPoseParameters) {
    const double gap = Get(*last.mount, q) - Get(*batch.mount, q);
    EXPECT_LE(std::abs(gap), 0.3 * Get(*batch.mount_sigma, q))
        << PoseParameterName(q) << ": online " << Get(*last.mount, q) << " batch "
        << Get(*batch.mount, q) << " +- " << Get(*batch.mount_sigma, q);
  }
  double online_sq = 0.0, batch_sq = 0.0;
  int n = 0;
  for (size_t i = 0; i < d.frames.size(); ++i) {
    ASSERT_TRUE(online[i].used) << online[i].reason;
    ASSERT_TRUE(online[i].pose && batch.frames[i].ok);
    const double truth = d.frames[i].truth->height;
    online_sq += std::pow(online[i].pose->height - truth, 2);
    batch_sq += std::pow(batch.frames[i].pose.height - truth, 2);
    ++n;
  }
  const double online_rms = std::sqrt(online_sq / n), batch_rms = std::sqrt(batch_sq / n);
  EXPECT_LE(online_rms, 1.3 * batch_rms) << "online " << online_rms << " m, batch " << batch_rms;
  RecordProperty("online_height_rms_mm", std::to_string(online_rms * 1e3));
  RecordProperty("batch_height_rms_mm", std::to_string(batch_rms * 1e3));
}

// A remount of 1 deg in pitch: recalibrating within 2 s, valid again at the new mount within
// 10 s; never recalibrating before it.
TEST(OnlineCalibrator, ReportsARemountAndConvergesAgain) {
  Scenario s = Road(20.0, 600);
  s.mount_change = MountChange{};
  s.mount_change->time = 15.0;
  s.mount_change->pitch = 1.0;
  const Dataset d = Simulate(s);
  const std::vector<OnlineEstimate> e = Track(d, Huber());
  double recalibrating = -1.0, valid_again = -1.0;
  for (const OnlineEstimate& x : e) {
    if (*x.time < 15.0) {
      EXPECT_NE(x.state, TrackState::kRecalibrating) << "at " << *x.time << " s";
      continue;
    }
    if (recalibrating < 0.0 && x.state == TrackState::kRecalibrating) {
      recalibrating = *x.time;
      EXPECT_NE(x.state_reason.find("contradict the mount"), std::string::npos) << x.state_reason;
    }
    if (recalibrating >= 0.0 && valid_again < 0.0 && x.state == TrackState::kValid) {
      valid_again = *x.time;
      EXPECT_NEAR(x.mount->pitch, s.mount.pitch + 1.0, 3.0 * x.mount_sigma->pitch);
    }
  }
  ASSERT_GE(recalibrating, 15.0) << "the remount was not reported";
  EXPECT_LE(recalibrating - 15.0, 2.0);
  ASSERT_GE(valid_again, 0.0) << "not valid again";
  EXPECT_LE(valid_again - 15.0, 10.0);
}

// A drive whose body pitches and rolls as exponentially correlated motions (RMS deg, correlation
// tau s), the road's sinusoids from a Lorentzian spectrum, as benchmarks/track_drives.py's
// motion_drive (its random phases from std::mt19937_64; its heave a few cm), at 2 / tau m/s.
Scenario BodyMotion(double pitch, double roll, double tau, double noise, double fps, int frames,
                    std::uint64_t seed) {
  Scenario s = Road(fps, frames, seed);
  const double wheelbase = s.vehicle.wheelbase, track = s.vehicle.track;
  const double speed = 2.0 / tau, scale = speed / s.drive.speed;
  const double f_lo = 0.04 / tau, f_hi = 0.8 * speed / wheelbase, df = 1.0 / 200.0;
  std::mt19937_64 random(seed);
  const auto phase = [&random] { return 360.0 * static_cast<double>(random() >> 11) * 0x1p-53; };
  s.road = RoadOptions{};
  s.road.type = RoadType::kSinusoids;
  double total = 0.0;
  for (double f = df; f <= f_hi; f += df) {
    if (f >= f_lo) total += 1.0 / (1.0 + std::pow(2.0 * M_PI * f * tau, 2));
  }
  for (double f = df; f <= f_hi; f += df) {
    if (f < f_lo) continue;
    const double share = 1.0 / (1.0 + std::pow(2.0 * M_PI * f * tau, 2)) / total;
    const double wavelength = speed / f, x = M_PI * wheelbase / wavelength;
    const double a_pitch = std::sqrt(2.0 * share) * pitch * M_PI / 180.0;
    const double a_roll = std::sqrt(2.0 * share) * roll * M_PI / 180.0;
    s.road.sinusoids.push_back({a_pitch * wheelbase / (2.0 * std::max(std::abs(std::sin(x)), 0.3)),
                                wavelength, phase(), TrackSelection::kBoth});
    const double b = a_roll * track / (2.0 * std::max(std::abs(std::cos(x)), 0.3));
    const double p = phase();
    s.road.sinusoids.push_back({b, wavelength, p, TrackSelection::kLeft});
    s.road.sinusoids.push_back({b, wavelength, p + 180.0, TrackSelection::kRight});
  }
  s.drive.speed = speed;
  s.drive.lateral_wander.wavelength *= scale;
  s.drive.lateral_wander.amplitude *= scale;
  s.drive.heading_wander.wavelength *= scale;
  s.observation.sigma_px = noise;
  return s;
}

// Issue #26's held-out drive: body pitch 0.3 deg and roll 0.5 deg RMS, 0.5 s correlation, 0.5 px
// noise, 20 fps, the pitch knocked by +1 deg at 30 s (1 deg is 5.4 sigma of a 2-second mean of
// that pitch). Reported recalibrating within 2 s, valid again at the new mount within 10 s after
// that, never recalibrating before. It stayed valid for the whole second half before the
// change test went per component and over longer sums (its chi2 per component 1.5-4.7 against
// 10), its mount ending 4.5 sigma off.
TEST(OnlineCalibrator, ReportsAKnockAtARoughBodyMotion) {
  Scenario s = BodyMotion(0.3, 0.5, 0.5, 0.5, 20.0, 1200, 3);
  s.mount_change = MountChange{};
  s.mount_change->time = 30.0;
  s.mount_change->pitch = 1.0;
  const Dataset d = Simulate(s);
  const std::vector<OnlineEstimate> e = Track(d, Huber());
  double recalibrating = -1.0, valid_again = -1.0;
  for (const OnlineEstimate& x : e) {
    if (*x.time < 30.0) {
      EXPECT_NE(x.state, TrackState::kRecalibrating) << "at " << *x.time << " s";
      continue;
    }
    if (recalibrating < 0.0 && x.state == TrackState::kRecalibrating) recalibrating = *x.time;
    if (recalibrating >= 0.0 && valid_again < 0.0 && x.state == TrackState::kValid) {
      valid_again = *x.time;
      EXPECT_NEAR(x.mount->pitch, s.mount.pitch + 1.0, 3.0 * x.mount_sigma->pitch);
    }
  }
  ASSERT_GE(recalibrating, 30.0) << "the knock was not reported";
  EXPECT_LE(recalibrating - 30.0, 2.0);
  ASSERT_GE(valid_again, 0.0) << "not valid again";
  EXPECT_LE(valid_again - recalibrating, 10.0);
  RecordProperty("reported_after_s", std::to_string(recalibrating - 30.0));
}

// Calibrating says what it lacks and how far it is; valid comes once the targets hold for
// confirm_frames frames; the first estimate has a pose and a mount with sigma.
TEST(OnlineCalibrator, SaysWhatCalibratingLacks) {
  const Dataset d = Simulate(Road(20.0, 200));
  const std::vector<OnlineEstimate> e = Track(d, Huber());
  ASSERT_TRUE(e[0].used);
  EXPECT_EQ(e[0].state, TrackState::kCalibrating);
  EXPECT_NE(e[0].state_reason.find("1 of 20 frames"), std::string::npos) << e[0].state_reason;
  EXPECT_GT(e[0].progress, 0.0);
  EXPECT_LT(e[0].progress, 100.0);
  ASSERT_TRUE(e[0].pose && e[0].sigma && e[0].mount && e[0].mount_sigma);
  double last_progress = 0.0;
  int valid_at = -1;
  for (size_t i = 0; i < e.size(); ++i) {
    if (e[i].state == TrackState::kCalibrating) {
      EXPECT_GE(e[i].progress, 0.0);
      EXPECT_LE(e[i].progress, 99.0);
      last_progress = e[i].progress;
    } else if (valid_at < 0) {
      EXPECT_EQ(e[i].state, TrackState::kValid);
      valid_at = static_cast<int>(i);
    }
  }
  ASSERT_GT(valid_at, 0) << "never valid in 10 s";
  EXPECT_GT(last_progress, 80.0);
  EXPECT_EQ(e[valid_at].progress, 100.0);
  for (size_t i = valid_at; i < e.size(); ++i) EXPECT_EQ(e[i].state, TrackState::kValid) << i;
}

// A mount outside the user's limits is invalid (with the limit in words), after confirm_frames.
TEST(OnlineCalibrator, AMountOutsideTheLimitsIsInvalid) {
  const Dataset d = Simulate(Road(20.0, 200));
  OnlineOptions o = Huber();
  MountLimit limit;
  limit.parameter = PoseParameter::kPitch;
  limit.min = -5.0;  // the mount's pitch is -6
  limit.max = 0.0;
  o.limits.push_back(limit);
  const std::vector<OnlineEstimate> e = Track(d, o);
  EXPECT_EQ(e.back().state, TrackState::kInvalid);
  EXPECT_NE(e.back().state_reason.find("mount pitch"), std::string::npos) << e.back().state_reason;
  for (const OnlineEstimate& x : e) EXPECT_NE(x.state, TrackState::kValid);
}

// Frames it cannot use are reported with the batch's reasons, and the stream goes on.
TEST(OnlineCalibrator, ReportsTheFramesItDoesNotUse) {
  Dataset d = Simulate(Road(20.0, 30));
  OnlineCalibrator calibrator(d, Huber());
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(calibrator.Update(d.frames[i]).used);
  // The same id again.
  OnlineEstimate e = calibrator.Update(d.frames[9]);
  EXPECT_FALSE(e.used);
  EXPECT_NE(e.reason.find("000009"), std::string::npos) << e.reason;
  // Rejected by frame selection.
  Frame rejected = d.frames[10];
  rejected.rejected = "vanishing point outside the band";
  e = calibrator.Update(rejected);
  EXPECT_FALSE(e.used);
  EXPECT_NE(e.reason.find("vanishing point outside the band"), std::string::npos) << e.reason;
  // A frame whose points all coincide: the closed form's geometry check.
  Frame degenerate = d.frames[11];
  for (LineObservation& line : degenerate.lines) {
    for (Eigen::Vector2d& p : line.points) p = line.points.front();
  }
  e = calibrator.Update(degenerate);
  EXPECT_FALSE(e.used);
  EXPECT_FALSE(e.reason.empty());
  EXPECT_TRUE(e.mount.has_value());  // the mount so far is still reported
  // A line of a set the header does not have.
  Frame unknown = d.frames[12];
  unknown.lines[0].set = "no_such_set";
  e = calibrator.Update(unknown);
  EXPECT_FALSE(e.used);
  EXPECT_NE(e.reason.find("no_such_set"), std::string::npos) << e.reason;
  // And the next good frame is used.
  EXPECT_TRUE(calibrator.Update(d.frames[13]).used);
}

// The floor under the mount's sigma: its prior's sigma until correlation_time seconds are driven
// (frames without a time taken as 30 per second), then below it.
TEST(OnlineCalibrator, TheMountsSigmaHasAFloorUntilTheDriveIsLongEnough) {
  Dataset d = Simulate(Road(20.0, 100));
  const OnlineOptions o = Huber();
  const std::vector<OnlineEstimate> timed = Track(d, o);
  for (Frame& f : d.frames) f.time.reset();
  const std::vector<OnlineEstimate> untimed = Track(d, o);
  for (const std::vector<OnlineEstimate>* e : {&timed, &untimed}) {
    ASSERT_TRUE((*e)[10].mount_sigma);
    EXPECT_GE((*e)[10].mount_sigma->roll, o.refine.body_roll_sigma);  // 0.5 s and 0.37 s driven
    EXPECT_GE((*e)[10].mount_sigma->yaw, o.refine.heading_sigma);
  }
  // 5 s driven: the floor is the motion's RMS times sqrt(3 / 5), below the prior's.
  EXPECT_LT(timed.back().mount_sigma->roll, o.refine.body_roll_sigma);
}

TEST(OnlineCalibrator, RefusesOptionsItCannotHonour) {
  const Dataset d = Simulate(Road(20.0, 2));
  const auto refused = [&](OnlineOptions o, const std::string& what) {
    try {
      OnlineCalibrator c(d, o);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  OnlineOptions o;
  o.refine.model = RefineModel::kPerFrame;
  refused(o, "model");
  o = {};
  o.refine.estimate_offsets = true;
  refused(o, "estimate_offsets");
  o = {};
  o.refine.temporal_sigma[1] = 0.1;
  refused(o, "temporal_sigma");
  o = {};
  o.window = 1;
  refused(o, "window");
  o = {};
  o.change_frames = o.window;
  refused(o, "change_frames");
  o = {};
  o.memory = 0.0;
  refused(o, "memory");
  o = {};
  o.process_noise = std::array<double, 5>{0.0, -0.01, 0.0, 0.0, 0.0};
  refused(o, "process_noise.pitch");
  o = {};
  o.change_calibration = -1.0;
  refused(o, "change_calibration");
  o = {};
  o.detect_seconds = NAN;
  refused(o, "detect_seconds");
  o = {};
  o.target_sigma[3] = 0.0;
  refused(o, "target_sigma.height");
  o = {};
  o.limits.push_back(MountLimit{PoseParameter::kRoll, 2.0, 1.0});
  refused(o, "limits.roll");
}

}  // namespace
}  // namespace groundcal
