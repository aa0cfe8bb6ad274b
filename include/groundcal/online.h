// Online calibration: the mount model (refine.h) estimated while the robot drives, one frame at a
// time, with the pose of every frame, the mount so far, their sigma and a state a person can
// trust (groundcal track).
//
// Method: a fixed-lag smoother (problems/online.cc). The newest `window` frames are in one Ceres
// problem of the mount model (the mount, each frame's body motion under its zero-mean prior),
// solved again after every frame from the previous solution: one Gauss-Newton step on the Schur
// complement of the bodies, each frame's blocks taken through the problem's cost functions and
// the step halved until the cost falls, with Ceres' own solve of the window for the first frame
// and wherever that step does not lower the cost. A frame is linearised again (its Jacobians,
// and its lines' weights under a robust loss) at each of its first four frames in the window and
// then at every tenth; between, its gradient is carried to the current point through its blocks
// (exact for its quadratic model), so that a frame's update costs a window's cost evaluation and
// about 14 frames' Jacobians (0.45 ms at a window of 100; Ceres' solve of the whole window at
// every frame took 1.6 ms). A frame that leaves the window is
// marginalised: its information on the mount, with its body eliminated (the Schur complement of
// the refinement's covariance), and its gradient there become part of a Gaussian prior on the
// mount, so that the mount keeps what every earlier frame said at the cost of one 5 x 5 block.
// The pixel sigma that whitens the residuals is the first used frame's (as the batch's seed, or
// the one given); the sigma reported are scaled by the a-posteriori pixel sigma of all the frames
// so far. With every mount component observed (a heading and a lateral prior given) and 20 frames
// or more, the mount's covariance is the drive's own, as the batch's (refine.h, `covariance`): a
// sandwich of the frames' scores with their autocovariance in time (Newey-West), from the newest
// kOnlineScoreHistory frames. Two shares are added where the batch has none: the lines' offsets
// are held at the dataset's, and their offset_sigma reaches the mount (and each frame) through
// the derivative of the solution by them (A diag(offset_sigma^2) A^T); and each mount sigma is at
// least the floor of `correlation_time` below. A mount component without a prior is held, as the
// batch holds it, at the mean of the used frames' closed forms, and has no sigma
// (`unobservable`). The cost of a frame's update grows with the window, not with the drive: the
// newest change_frames frames and the oldest are evaluated again at every frame (their scores,
// their information on the mount), and five of the others in turn.
//
// State:
//   calibrating    too little data yet: fewer than min_frames frames, or a mount sigma above its
//                  target; `progress` says how far (0-100) and `state_reason` what is missing;
//   valid          the targets met for confirm_frames frames in a row, the mount within limits;
//   recalibrating  the newest frames contradict the mount (the camera was knocked or remounted):
//                  the change test below fired; the window and the prior are reset, the frame
//                  that fired it starts them again, and the mount converges anew (then valid
//                  again);
//   invalid        converged, but the mount lies outside the limits set: when the targets are
//                  met with the mount outside them, or once valid for confirm_frames frames in a
//                  row outside them (back to valid the same way).
// Change test (in the valid and invalid states): for the newest k = change_frames frames, and
// 2k, 4k ... while fewer than the window, the step they alone would take from the mount (their
// information inverse times the sum G of their scores on the mount, each frame's gradient with
// its body eliminated) against its covariance under a steady mount, from the drive's own score
// series older than the longest sum (the sum's covariance from the series' autocovariance: a
// road wave keeps consecutive frames' scores correlated; kept over a reset, as the road's):
// z^2 = step^2 / variance per observed component, the largest over the components and sums.
// Above the threshold (change_threshold, and change_calibration times the 99th percentile of
// the drive's own z^2, below) for change_confirm frames in a row, the state turns
// recalibrating. Per component and in the mount's own terms, a knock of one component keeps its
// whole z^2 (a chi2 averaged over five components, against 10, missed a 1 deg knock at a body
// pitch of 0.3 deg RMS: issue #26). A sum runs once the series older than it holds eight sums'
// worth of frames.
// Process noise: the mount takes a random walk (process_noise), so that the prior forgets; the
// drive's covariance and the sigma floor weigh the frames as the prior holds them.
// Not supported online (Check() refuses them): the per_frame model, temporal priors, estimated
// offsets and intrinsics.
#pragma once

#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/refine.h"
#include "groundcal/track_estimate.h"

namespace groundcal {

// A range the user allows one mount number in (deg or m); outside it the state is invalid.
struct MountLimit {
  PoseParameter parameter = PoseParameter::kPitch;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
};

// Scores kept for the drive's covariance and the change test (the newest ones), and the most lags
// of their autocovariance the drive's covariance takes (10 s at 20 frames per second).
constexpr int kOnlineScoreHistory = 2000;
constexpr int kOnlineMaxLag = 200;

struct OnlineOptions {
  // The mount model's options (model, loss, pixel sigma, the body's priors, tolerances): as the
  // batch's, with `model` mount, and defaults of its own. max_iterations is Ceres' iterations per
  // frame where Ceres solves the window (above): one, as the Gauss-Newton step takes one; the
  // window starts from the last frame's solution, and each frame is solved again at every frame
  // it stays in the window (the mount ends within 0.13 of the batch's sigma of the batch's own
  // solution over undulating_road, online_test). And a
  // heading and a lateral prior, 1 deg and 0.3 m (a car's wander in its lane),
  // so that every mount component is observed and has a sigma from the drive itself: without
  // them the mount's yaw and lateral are held at the closed forms' running mean and reported
  // unobservable, as the batch's are (its defaults have no such prior).
  RefineOptions refine = [] {
    RefineOptions o;
    o.model = RefineModel::kMount;
    o.max_iterations = 1;
    o.heading_sigma = 1.0;
    o.lateral_sigma = 0.3;
    return o;
  }();
  int window = 100;     // frames in the smoother's problem (>= 2)
  int min_frames = 20;  // used frames (since the start or a reset) before valid (>= 1)
  // The mount's sigma that valid needs, per observed component, in PoseParameter order (deg,
  // deg, deg, m, m).
  std::array<double, 5> target_sigma = {1.0, 0.3, 0.75, 0.02, 0.25};
  // The correlation time of the body's motion (and of the heading and lateral wander), taken as
  // exponential: a floor under the mount's sigma, per component, of its prior's sigma until the
  // drive since the start (or reset) is twice this long, then of the motion's RMS (the frames'
  // bodies) times the standard deviation of the mean over the T seconds driven of an
  // Ornstein-Uhlenbeck process of unit variance, sqrt(2x - 2x^2 (1 - exp(-1/x))), x = tau / T
  // (sqrt(2 tau / T) for a long drive). The drive's own covariance cannot see a wander slower
  // than the drive (a series' mean hides it): on a class C road a car's roll wanders 0.75 deg
  // RMS, and its mean over the first second was 0.64 deg off, over the first 5 s 0.42 deg, where
  // that covariance said 0.13. Frames without a time (an image folder) are taken as 30 per second
  // for it.
  double correlation_time = 1.5;  // s, >= 0
  // The mount's random walk (process noise), per component in PoseParameter order (deg/sqrt(s),
  // m/sqrt(s)), added to the marginalised prior's covariance as each frame leaves the window, so
  // that the prior forgets: an error the frames left in it (a knock the change test did not see)
  // is pulled out by the newest frames, and the mount's sigma says how much the prior still
  // knows. Empty: from the drive, so that the prior holds about `memory` seconds of it: each
  // component's walk over `memory` seconds is as large as the sigma that the information of
  // that many seconds of frames gives (the window's frames' mean information on it, the frames'
  // interval). A 0 holds that component's prior as it is.
  std::optional<std::array<double, 5>> process_noise;
  double memory = 30.0;     // s, > 0: the drive's own process noise (above)
  int confirm_frames = 10;  // hysteresis: frames in a row before valid, invalid or back (>= 1)
  // The change test sums the newest change_frames frames' scores, and 2, 4, ... times as many
  // while fewer than the window (>= 2, < window).
  int change_frames = 20;
  // The largest z^2 (per component and sum) that counts as a change: at least this (> 0), and
  // at least change_calibration times the 99th percentile of the drive's own z^2 so far (its
  // steady mount: a road whose scores have heavier tails than a Gaussian's raises it; 0: off).
  double change_threshold = 25.0;
  double change_calibration = 1.5;  // >= 0
  int change_confirm = 5;           // frames in a row above it before recalibrating (>= 1)
  // > 0: valid also needs that a change of each observed component by 3 times its target sigma
  // would be seen by the change test within this many seconds (its threshold times the sigma
  // of the step of its longest sum, scaled as 1 / sqrt(time); before the sums' covariance is
  // known, the body's RMS as an exponentially correlated motion of correlation_time), and a
  // valid or invalid mount turns calibrating again when that fails for confirm_frames frames:
  // valid is then never reported with the mount more than 3 sigma off for longer than this
  // without the change being reported. At a rough body motion (a 2-s mean of the pitch's
  // sigma near 0.3 deg) it is not valid at all. 0: off.
  double detect_seconds = 0.0;
  std::vector<MountLimit> limits;  // empty: no limits

  // Throws InputError naming the option.
  void Check() const;
};

class OnlineCalibrator {
 public:
  // `header`: the camera, camera_position.x and line sets of the frames to come (its frames are
  // not used; Dataset::CheckHeader holds). Throws InputError for a bad header or options.
  OnlineCalibrator(const Dataset& header, const OnlineOptions& options = {});
  ~OnlineCalibrator();
  OnlineCalibrator(const OnlineCalibrator&) = delete;
  OnlineCalibrator& operator=(const OnlineCalibrator&) = delete;

  // One frame's observations, in time order. A frame that breaks the dataset's rules (Frame::Check
  // in the header; the id of one of the last 10 000 frames; a time before the last), has
  // `rejected`, or that the closed form cannot seed is not used, with the reason; the estimator
  // goes on. Where Ceres cannot solve the window with a frame in it, that frame is not used and
  // the calibration starts again from the next one (recalibrating, with the reason). The memory
  // does not grow with the stream.
  OnlineEstimate Update(const Frame& frame);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace groundcal
