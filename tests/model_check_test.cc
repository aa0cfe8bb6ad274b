// The self-check of a refinement (model_check.h, CheckModel): a hand-held set of photographs is no
// mount (the mount model is refused, the per-frame model fits), a camera on a moving body is one
// (the mount fits), noise-free frames say nothing either way, and residuals far above a given
// pixel sigma are refused.
#include "groundcal/model_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "fixtures/worked_example.h"
#include "groundcal/refine.h"
#include "groundcal/target.h"
#include "test_util.h"

namespace groundcal {
namespace {

const std::vector<double> kOffsets = {-3.6, -1.8, 0.0, 1.8, 3.6};

// Frames of the lanes (and of lines across them, X = 3 .. 14 m), each through its pose, with
// `sigma` px of noise.
Dataset Frames(const std::vector<GroundPose>& poses, double sigma, std::mt19937_64* rng) {
  Dataset d;
  d.camera = fixtures::WorkedExampleCamera();
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = kOffsets;
  d.line_sets.push_back(lanes);
  std::vector<double> across, along, distances;
  for (double x = 3.0; x <= 14.0; x += 1.0) across.push_back(-x);
  for (double y = -4.0; y <= 4.0; y += 0.5) along.push_back(y);
  for (int k = 0; k < 20; ++k) distances.push_back(2.0 + 28.0 * k / 19.0);
  LineSet cross;
  cross.name = "across";
  cross.direction_deg = 90.0;
  cross.offsets = across;
  d.line_sets.push_back(cross);
  const Eigen::Matrix3d K = d.camera.K();
  for (const GroundPose& pose : poses) {
    Frame f;
    f.id = std::to_string(d.frames.size());
    const LineSetView lanes = testing::SyntheticView(K, d.camera.width, d.camera.height, pose,
                                                     "lanes", 0.0, kOffsets, distances, sigma, rng);
    const LineSetView cross = testing::SyntheticView(K, d.camera.width, d.camera.height, pose,
                                                     "across", 90.0, across, along, sigma, rng);
    for (const LineSetView* view : {&lanes, &cross}) {
      const std::vector<double>& offsets = view == &lanes ? kOffsets : across;
      for (std::size_t k = 0; k < view->points.size(); ++k) {
        const int index = static_cast<int>(
            std::find(offsets.begin(), offsets.end(), view->offsets[k]) - offsets.begin());
        f.lines.push_back({view->name, index, view->points[k]});
      }
    }
    f.truth = pose;
    d.frames.push_back(std::move(f));
  }
  return d;
}

RefineOptions Options(RefineModel model) {
  RefineOptions o = CalibrationDefaults();
  o.model = model;
  o.threads = 1;
  return o;
}

// Photographs taken by hand: each its own pitch, roll and height, far beyond a body's motion.
TEST(CheckModel, AHandHeldSetIsNoMount) {
  std::mt19937_64 rng(26);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<GroundPose> poses;
  for (int k = 0; k < 12; ++k)
    poses.push_back(GroundPose{5.0 * u(rng), -20.0 + 8.0 * u(rng), 6.0 * u(rng), 1.2 + 0.5 * u(rng),
                               0.5 * u(rng), std::nullopt});
  const Dataset d = Frames(poses, 0.3, &rng);
  const RefineOptions mount = Options(RefineModel::kMount);
  const Result refined = Refine(d, mount);
  ASSERT_EQ(refined.summary.ok, 12);
  const ModelCheck check = CheckModel(d, refined, mount, "--model per_frame");
  ASSERT_TRUE(check.per_frame_rms_px);
  std::cout << "hand-held: mount residual " << check.rms_px << " px, per frame "
            << *check.per_frame_rms_px << " px; the body's motion " << check.body_ratio
            << " times its prior\n";
  // The body took up most of the frames' differences: the residuals are only twice the
  // per-frame model's, the body's motion many times its priors.
  EXPECT_FALSE(check.fits);
  EXPECT_GT(check.rms_px, *check.per_frame_rms_px);
  EXPECT_GT(check.body_ratio, 3.0);
  EXPECT_NEAR(*check.per_frame_rms_px, 0.3, 0.05);
  EXPECT_NE(check.problem.find("the frames do not share one mount: residual "), std::string::npos)
      << check.problem;
  EXPECT_NE(check.problem.find("use --model per_frame"), std::string::npos) << check.problem;
  EXPECT_EQ(check.rms_px, *ResidualRms(refined));

  // The per-frame model explains them: it fits, against the noise they have too.
  RefineOptions per_frame = Options(RefineModel::kPerFrame);
  EXPECT_TRUE(CheckModel(d, Refine(d, per_frame), per_frame).fits);
  per_frame.pixel_sigma = 0.3;
  const ModelCheck given = CheckModel(d, Refine(d, per_frame), per_frame);
  EXPECT_TRUE(given.fits) << given.problem;
  ASSERT_TRUE(given.pixel_sigma);
  EXPECT_FALSE(given.per_frame_rms_px);  // not the mount model: nothing to compare with
  // A pixel sigma far below the noise the frames have: the model does not explain them.
  per_frame.pixel_sigma = 0.05;
  const ModelCheck small = CheckModel(d, Refine(d, per_frame), per_frame);
  EXPECT_FALSE(small.fits);
  EXPECT_NE(small.problem.find("against the pixel sigma of 0.05 px given"), std::string::npos)
      << small.problem;
}

// A camera on a car: one mount, the body pitching and rolling within its priors, the heading
// and the place in the lane free. The mount explains the frames as well as a pose per frame.
TEST(CheckModel, ACameraOnAMovingBodyIsOneMount) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<GroundPose> poses;
  for (int k = 0; k < 20; ++k)
    poses.push_back(GroundPose{1.2 + 1.0 * n(rng), -6.0 + 0.4 * n(rng), 0.7 + 0.4 * n(rng),
                               1.35 + 0.01 * n(rng), 0.3 * n(rng), std::nullopt});
  // With noise, the pixel sigma estimated; noise-free, the sigma given (residuals of 1e-13 px
  // against 0.01 px say nothing: min_excess_px).
  for (const double sigma : {0.5, 0.0}) {
    const Dataset d = Frames(poses, sigma, &rng);
    RefineOptions mount = Options(RefineModel::kMount);
    if (sigma == 0.0) mount.pixel_sigma = 0.5;
    const ModelCheck check = CheckModel(d, Refine(d, mount), mount);
    ASSERT_TRUE(check.per_frame_rms_px);
    std::cout << "noise " << sigma << " px: mount residual " << check.rms_px << " px, per frame "
              << *check.per_frame_rms_px << " px; the body's motion at most " << check.body_ratio
              << " times its prior\n";
    EXPECT_TRUE(check.fits) << check.problem;
    EXPECT_TRUE(check.problem.empty());
    EXPECT_LT(check.body_ratio, 1.0);
  }
}

TEST(CalibrationModel, AChessboardIsHeldByHand) {
  Target board;
  board.chessboard = TargetChessboard{9, 6, 0.025};
  EXPECT_EQ(CalibrationModel(board), RefineModel::kPerFrame);
  Target lanes;
  lanes.line_sets.emplace_back();
  lanes.line_sets.back().set.name = "lanes";
  lanes.line_sets.back().set.offsets = kOffsets;
  EXPECT_EQ(CalibrationModel(lanes), RefineModel::kMount);
}

}  // namespace
}  // namespace groundcal
