// The Ceres refinement: exactness without noise, statistical efficiency against the
// Cramer-Rao bound with pixel noise and outliers, the uncertainty it reports, and its errors.
#include "groundcal/refine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fixtures/worked_example.h"
#include "groundcal/baselines.h"
#include "groundcal/closed_form.h"
#include "groundcal/error.h"
#include "groundcal/metrics.h"
#include "groundcal/projection.h"
#include "groundcal/simulator.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::WorkedExampleK;
using testing::WorkedExamplePose;

const std::vector<double> kOffsets = {-1.22, 0.0, 1.22};

std::vector<double> WorkedExampleDistances() {
  std::vector<double> d;
  for (int k = 0; k < 20; ++k) d.push_back(2.0 + 18.0 * k / 19.0);
  return d;
}

Dataset PaperDataset() {
  Dataset d;
  d.camera = fixtures::WorkedExampleCamera();
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = kOffsets;
  d.line_sets.push_back(lanes);
  return d;
}

// A frame seeing the lanes through `pose` with noise `sigma`; a fraction `outliers` of the
// points is moved 20-50 px across the line.
Frame MakeFrame(const GroundPose& pose, int index, double sigma, double outliers,
                std::mt19937_64* rng) {
  const LineSetView view = testing::SyntheticView(WorkedExampleK(), 640, 480, pose, "lanes", 0.0,
                                                  kOffsets, WorkedExampleDistances(), sigma, rng);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Frame f;
  f.id = std::to_string(index);
  f.time = index / 30.0;
  const GroundFromCamera g = GroundFromCamera::FromPose(pose);
  for (size_t k = 0; k < view.points.size(); ++k) {
    LineObservation obs;
    obs.set = "lanes";
    obs.index = static_cast<int>(k);
    obs.points = view.points[k];
    const Eigen::Vector3d line =
        ImageOfGroundLine(WorkedExampleK(), g, Eigen::Vector3d::UnitX(), kOffsets[k]);
    for (auto& p : obs.points) {
      if (unit(*rng) < outliers) {
        const double size = 20.0 + 30.0 * unit(*rng);
        p += (unit(*rng) < 0.5 ? -size : size) * line.head<2>();
      }
    }
    f.lines.push_back(obs);
  }
  f.truth = pose;
  return f;
}

TEST(Refine, NoiseFreeConvergesToTruthFromAPerturbedSeed) {
  Dataset dataset = PaperDataset();
  std::mt19937_64 rng(1);
  std::vector<std::optional<GroundPose>> initial;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    GroundPose pose = testing::RandomPose(rng);
    pose.height = 0.5 + 0.05 * i;
    dataset.frames.push_back(MakeFrame(pose, i, 0.0, 0.0, &rng));
    // Several degrees and 10 cm away.
    GroundPose seed = pose;
    seed.yaw += 4.0 * u(rng);
    seed.pitch += 4.0 * u(rng);
    seed.roll += 4.0 * u(rng);
    seed.height += 0.1;
    seed.lateral -= 0.1;
    initial.push_back(seed);
  }
  RefineOptions options;
  options.pixel_sigma = 0.5;
  const Result result = Refine(dataset, initial, options);
  ASSERT_EQ(result.summary.ok, 20);
  for (size_t i = 0; i < result.frames.size(); ++i) {
    const auto diff = testing::MaxDifference(result.frames[i].pose, *dataset.frames[i].truth);
    EXPECT_LT(diff.angle_deg, 1e-8) << "frame " << i;
    EXPECT_LT(diff.length_m, 1e-8) << "frame " << i;
    EXPECT_LT(*result.frames[i].rms_px, 1e-8);
    ASSERT_TRUE(result.frames[i].pose_closed_form.has_value());
  }
}

TEST(Refine, NoiseFreeMountModel) {
  // A vehicle standing still: every frame sees the mount.
  Dataset dataset = PaperDataset();
  std::mt19937_64 rng(2);
  std::vector<std::optional<GroundPose>> initial;
  for (int i = 0; i < 10; ++i) {
    dataset.frames.push_back(MakeFrame(WorkedExamplePose(), i, 0.0, 0.0, &rng));
    GroundPose seed = WorkedExamplePose();
    seed.pitch += 3.0;
    seed.roll -= 2.0;
    seed.height += 0.1;
    initial.push_back(seed);
  }
  RefineOptions options;
  options.model = RefineModel::kMount;
  options.pixel_sigma = 0.5;
  options.heading_sigma = 1.0;
  options.lateral_sigma = 0.1;
  const Result result = Refine(dataset, initial, options);
  ASSERT_TRUE(result.mount.has_value());
  const auto diff = testing::MaxDifference(*result.mount, WorkedExamplePose());
  EXPECT_LT(diff.angle_deg, 1e-8);
  EXPECT_LT(diff.length_m, 1e-8);
  ASSERT_TRUE(result.mount_sigma.has_value());
}

struct Efficiency {
  Eigen::Matrix<double, 5, 1> rmse, reported, spread, bound;
};

// Refines `trials` independent noisy frames of the worked example (one dataset, per-frame
// model) and compares the errors with the bound and with the reported sigma.
Efficiency Measure(int trials, double outliers, LossType loss, uint64_t seed) {
  Dataset dataset = PaperDataset();
  std::mt19937_64 rng(seed);
  for (int i = 0; i < trials; ++i) {
    dataset.frames.push_back(MakeFrame(WorkedExamplePose(), i, 0.5, outliers, &rng));
  }
  RefineOptions options;
  options.loss = loss;
  options.loss_scale = 1.0;
  const Result result = Refine(dataset, options);
  EXPECT_EQ(result.summary.ok, trials);
  Efficiency e;
  Eigen::Matrix<double, 5, 1> sum = Eigen::Matrix<double, 5, 1>::Zero(), sum_sq = sum,
                              sum_sigma = sum;
  for (const FrameResult& f : result.frames) {
    const PoseError d = PoseDifference(f.pose, WorkedExamplePose());
    Eigen::Matrix<double, 5, 1> v;
    v << d.yaw, d.pitch, d.roll, d.height, d.lateral;
    sum += v;
    sum_sq += v.cwiseProduct(v);
    EXPECT_TRUE(f.sigma.has_value());
    if (f.sigma) {
      sum_sigma += Eigen::Matrix<double, 5, 1>(f.sigma->yaw, f.sigma->pitch, f.sigma->roll,
                                               f.sigma->height, f.sigma->lateral);
    }
  }
  const double n = trials;
  e.rmse = (sum_sq / n).cwiseSqrt();
  e.spread = ((sum_sq - sum.cwiseProduct(sum) / n) / (n - 1)).cwiseSqrt();
  e.reported = sum_sigma / n;
  std::mt19937_64 unused(0);
  const LineSetView exact =
      testing::SyntheticView(WorkedExampleK(), 640, 480, WorkedExamplePose(), "lanes", 0.0,
                             kOffsets, WorkedExampleDistances(), 0.0, &unused);
  e.bound =
      CramerRaoBound(WorkedExampleK(), WorkedExamplePose(), {exact}, 0.5).diagonal().cwiseSqrt();
  const char* names[] = {"yaw", "pitch", "roll", "height", "lateral"};
  for (int i = 0; i < 5; ++i) {
    std::cout << names[i] << ": RMSE/sqrt(CRLB) " << e.rmse[i] / e.bound[i]
              << ", reported sigma / spread " << e.reported[i] / e.spread[i] << '\n';
  }
  return e;
}

TEST(RefineEfficiency, ReachesTheBoundAndReportsItsSpread) {
  const Efficiency e = Measure(300, 0.0, LossType::kTrivial, 11);
  for (int i = 0; i < 5; ++i) {
    EXPECT_LT(e.rmse[i], 1.15 * e.bound[i]) << "parameter " << i;
    EXPECT_NEAR(e.reported[i] / e.spread[i], 1.0, 0.2) << "parameter " << i;
  }
}

TEST(RefineEfficiency, CauchyLossWithTenPercentOutliers) {
  const Efficiency e = Measure(300, 0.10, LossType::kCauchy, 12);
  for (int i = 0; i < 5; ++i) EXPECT_LT(e.rmse[i], 1.5 * e.bound[i]) << "parameter " << i;
}

TEST(Refine, FrameThatCannotBeSeededDoesNotStopTheOthers) {
  Dataset dataset = PaperDataset();
  std::mt19937_64 rng(3);
  for (int i = 0; i < 5; ++i)
    dataset.frames.push_back(MakeFrame(WorkedExamplePose(), i, 0.3, 0.0, &rng));
  dataset.frames[2].lines.resize(2);  // two lines, no lateral: no closed form
  const Result result = Refine(dataset);
  ASSERT_EQ(result.frames.size(), 5u);
  EXPECT_FALSE(result.frames[2].ok);
  EXPECT_NE(result.frames[2].error.find("cannot seed"), std::string::npos)
      << result.frames[2].error;
  EXPECT_EQ(result.summary.ok, 4);
  // A temporal prior seeds it from its neighbours and refines it.
  RefineOptions options;
  options.temporal_sigma = {0.5, 0.5, 0.5, 0.01, 0.01};
  const Result smooth = Refine(dataset, options);
  EXPECT_TRUE(smooth.frames[2].ok) << smooth.frames[2].error;
  EXPECT_EQ(smooth.summary.ok, 5);
}

TEST(Refine, BadOptionsAreRefused) {
  const Dataset dataset = [] {
    Dataset d = PaperDataset();
    std::mt19937_64 rng(4);
    d.frames.push_back(MakeFrame(WorkedExamplePose(), 0, 0.3, 0.0, &rng));
    return d;
  }();
  const auto refused = [&](const RefineOptions& o, const std::string& what) {
    try {
      Refine(dataset, o);
      ADD_FAILURE() << "accepted bad option " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  RefineOptions o;
  o.loss_scale = 0.0;
  refused(o, "loss_scale");
  o = RefineOptions();
  o.pixel_sigma = -1.0;
  refused(o, "pixel_sigma");
  o = RefineOptions();
  o.threads = 0;
  refused(o, "threads");
  o = RefineOptions();
  o.body_heave_sigma = -0.1;
  refused(o, "body_heave_sigma");
  o = RefineOptions();
  o.temporal_sigma[3] = std::nan("");
  refused(o, "temporal_sigma.height");
  EXPECT_THROW(ParseLossType("l2"), InputError);
  EXPECT_THROW(ParseRefineModel("global"), InputError);
  // Temporal priors need times.
  Dataset no_time = dataset;
  no_time.frames[0].time.reset();
  o = RefineOptions();
  o.temporal_sigma[0] = 1.0;
  EXPECT_THROW(Refine(no_time, o), InputError);
}

}  // namespace
}  // namespace groundcal

namespace groundcal {
namespace {

// Many frames of varied poses seen without noise, for the shared blocks: a set along X with
// the given true offsets and, with `grid`, a second set across X (direction 90 deg).
Dataset VariedFrames(int count, const std::vector<double>& true_offsets, bool grid, uint64_t seed) {
  Dataset dataset = PaperDataset();
  dataset.line_sets[0].offsets = true_offsets;
  std::vector<double> across;
  for (double x = 1.0; x <= 12.0; x += 1.0) across.push_back(-x);  // the lines X = 1 .. 12 m
  if (grid) {
    LineSet cross;
    cross.name = "across";
    cross.direction_deg = 90.0;
    cross.offsets = across;
    dataset.line_sets.push_back(cross);
  }
  std::vector<double> along;
  for (double d = -4.0; d <= 4.0; d += 0.5) along.push_back(d);
  std::mt19937_64 rng(seed);
  while (static_cast<int>(dataset.frames.size()) < count) {
    GroundPose pose = testing::RandomPose(rng);
    pose.x = 0.0;
    const LineSetView view =
        testing::SyntheticView(WorkedExampleK(), 640, 480, pose, "lanes", 0.0, true_offsets,
                               WorkedExampleDistances(), 0.0, &rng, false, 2, 300.0);
    if (view.points.size() < true_offsets.size()) continue;
    Frame f;
    f.id = std::to_string(dataset.frames.size());
    for (size_t k = 0; k < view.points.size(); ++k) {
      f.lines.push_back({"lanes", static_cast<int>(k), view.points[k]});
    }
    if (grid) {
      const LineSetView cross =
          testing::SyntheticView(WorkedExampleK(), 640, 480, pose, "across", 90.0, across, along,
                                 0.0, &rng, false, 2, 300.0);
      if (cross.points.size() < 3) continue;
      for (size_t k = 0; k < cross.points.size(); ++k) {
        const int index = static_cast<int>(
            std::find(across.begin(), across.end(), cross.offsets[k]) - across.begin());
        f.lines.push_back({"across", index, cross.points[k]});
      }
    }
    f.truth = pose;
    dataset.frames.push_back(f);
  }
  return dataset;
}

TEST(RefineSharedBlocks, IntrinsicsFromAFloorGrid) {
  // Lines in two ground directions at right angles: their vanishing directions must be
  // orthogonal, which fixes the intrinsics over many frames. The dataset's are 1-2 % off.
  Dataset dataset = VariedFrames(30, kOffsets, /*grid=*/true, 21);
  dataset.camera.fx = 480 * 1.02;
  dataset.camera.fy = 480 * 0.99;
  dataset.camera.cx = 320 + 3.0;
  dataset.camera.cy = 240 - 2.0;
  RefineOptions options;
  options.free_fx = options.free_fy = options.free_cx = options.free_cy = true;
  options.pixel_sigma = 0.5;
  const Result result = Refine(dataset, options);
  ASSERT_TRUE(result.intrinsics.has_value());
  EXPECT_NEAR(result.intrinsics->fx, 480.0, 1e-6);
  EXPECT_NEAR(result.intrinsics->fy, 480.0, 1e-6);
  EXPECT_NEAR(result.intrinsics->cx, 320.0, 1e-6);
  EXPECT_NEAR(result.intrinsics->cy, 240.0, 1e-6);
  for (size_t i = 0; i < result.frames.size(); ++i) {
    ASSERT_TRUE(result.frames[i].ok) << result.frames[i].error;
    const auto diff = testing::MaxDifference(result.frames[i].pose, *dataset.frames[i].truth);
    EXPECT_LT(diff.angle_deg, 1e-7);
    EXPECT_LT(diff.length_m, 1e-8);
    ASSERT_TRUE(result.frames[i].pose.x.has_value());
    EXPECT_NEAR(*result.frames[i].pose.x, 0.0, 1e-8);
  }
  // Held intrinsics are not reported.
  EXPECT_FALSE(Refine(dataset).intrinsics.has_value());
}

TEST(RefineSharedBlocks, OneDirectionDoesNotObserveTheIntrinsics) {
  // Three concurrent image lines have five degrees of freedom, exactly a pose's: with one line
  // set a frame's pose absorbs any change of the intrinsics. The covariance says so (no sigma)
  // instead of printing a number.
  Dataset dataset = VariedFrames(20, kOffsets, /*grid=*/false, 23);
  RefineOptions options;
  options.free_fx = true;
  const Result result = Refine(dataset, options);
  for (const FrameResult& f : result.frames) {
    EXPECT_TRUE(f.ok);
    EXPECT_FALSE(f.sigma.has_value());
  }
}

double CrossRatio(const std::vector<double>& a) {
  return ((a[2] - a[0]) * (a[3] - a[1])) / ((a[2] - a[1]) * (a[3] - a[0]));
}

// The refined offsets of the dataset's one line set (the offsets freed, 0.5 px of noise), one
// per offset.
void RefinedOffsets(const Dataset& dataset, std::vector<double>* offsets) {
  RefineOptions options;
  options.estimate_offsets = true;
  options.pixel_sigma = 0.5;
  const Result result = Refine(dataset, options);
  ASSERT_EQ(result.line_offsets.size(), 1u);
  *offsets = result.line_offsets[0].second;
  ASSERT_EQ(offsets->size(), dataset.line_sets[0].offsets.size());
}

TEST(RefineSharedBlocks, FourLinesFixTheCrossRatioOfTheOffsets) {
  // The lines are really at -1.22, 0, 1.30, 2.50, measured as -1.22, 0, 1.22, 2.44 with 10 cm of
  // uncertainty. The images of four lines fix one number of the offsets, their cross-ratio (a
  // projective invariant: the pencil of image lines has it too); the offsets' prior fixes the
  // rest (with the frames' lateral and height, which a common shift and scale imitate).
  const std::vector<double> truth = {-1.22, 0.0, 1.30, 2.50};
  Dataset dataset = VariedFrames(30, truth, /*grid=*/false, 22);
  dataset.line_sets[0].offsets = {-1.22, 0.0, 1.22, 2.44};
  dataset.line_sets[0].offset_sigma = 0.1;
  std::vector<double> o;
  ASSERT_NO_FATAL_FAILURE(RefinedOffsets(dataset, &o));
  // No line is held: each moves under its prior (10 cm), and less than that.
  const std::vector<double> measured = {-1.22, 0.0, 1.22, 2.44};
  bool moved = false;
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_LT(std::abs(o[k] - measured[k]), 0.1) << k;
    moved = moved || o[k] != measured[k];
  }
  EXPECT_TRUE(moved);
  // The soft prior (10 cm) still pulls a little against the pixels (sigma 0.5 px): the
  // measured offsets' cross-ratio is 0.03 away, the refined one within 1e-5.
  EXPECT_GT(std::abs(CrossRatio({-1.22, 0.0, 1.22, 2.44}) - CrossRatio(truth)), 1e-3);
  EXPECT_NEAR(CrossRatio(o), CrossRatio(truth), 1e-5);
  // Without the flag the offsets are held and not reported.
  EXPECT_TRUE(Refine(dataset).line_offsets.empty());
}

// Three painted markings 15 cm wide, each off as a whole (offset_groups: the edges and centre of
// one marking). Their exact widths give the images a scale, so the markings' gaps are observed
// (their common shift is the frames' lateral, which the prior settles); the lines of a marking
// keep their spacing exactly.
TEST(RefineSharedBlocks, AMarkingsLinesShiftAsOne) {
  const std::vector<double> centres = {-1.22, 0.0, 1.22};
  const double shift[3] = {0.03, 0.0, -0.05};
  std::vector<double> nominal, truth;
  for (int m = 0; m < 3; ++m) {
    for (double side : {-0.075, 0.0, 0.075}) {
      nominal.push_back(centres[m] + side);
      truth.push_back(centres[m] + side + shift[m]);
    }
  }
  Dataset dataset = VariedFrames(20, truth, /*grid=*/false, 23);
  dataset.line_sets[0].offsets = nominal;
  dataset.line_sets[0].offset_sigma = 0.1;
  dataset.line_sets[0].offset_groups = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  std::vector<double> o;
  ASSERT_NO_FATAL_FAILURE(RefinedOffsets(dataset, &o));
  for (int m = 0; m < 3; ++m) {
    EXPECT_NEAR(o[3 * m + 2] - o[3 * m], 0.15, 1e-12) << "marking " << m;
    EXPECT_NEAR(o[3 * m + 1] - o[3 * m], 0.075, 1e-12) << "marking " << m;
  }
  // The gaps between the markings, as painted (the nominal ones are 3 and 5 cm off).
  EXPECT_NEAR((o[3] - o[0]) - (nominal[3] - nominal[0]), shift[1] - shift[0], 1e-4);
  EXPECT_NEAR((o[6] - o[3]) - (nominal[6] - nominal[3]), shift[2] - shift[1], 1e-4);
}

// ---- situation e: ground points refined as points -----------------------------------------

// The paper's track seen as six ground points (situation e) in every frame.
Simulation SixPointDrive(int frames, double sigma, GroundFrame ground_frame) {
  Scenario s = ReadScenarioFile(testing::SourcePath("datasets/scenarios/paper_track.json"));
  s.observation.situation = Situation::kE;
  s.observation.sigma_px = sigma;
  s.observation.markers.clear();
  s.observation.pixel_decimals.reset();
  s.drive.frames = frames;
  s.drive.ground_frame = ground_frame;
  s.checkerboard.reset();
  return SimulateWithMotion(s);
}

TEST(RefineGroundPoints, NoiseFreeRecoversThePoseAndX) {
  // In the road frame the camera's X grows with the drive (up to 1 m/s * 0.5 s here) and is not
  // camera_position.x: the points observe it, the lines they lie on would not.
  const Simulation sim = SixPointDrive(6, 0.0, GroundFrame::kRoad);
  ASSERT_GT(*sim.dataset.frames.back().truth->x, sim.dataset.camera_x + 0.4);
  RefineOptions options;
  options.pixel_sigma = 0.5;
  const Result result = Refine(sim.dataset, options);
  ASSERT_EQ(result.summary.ok, 6);
  for (size_t i = 0; i < result.frames.size(); ++i) {
    const FrameResult& f = result.frames[i];
    const GroundPose& truth = *sim.dataset.frames[i].truth;
    ASSERT_TRUE(f.pose.x.has_value()) << "frame " << i;
    EXPECT_NEAR(*f.pose.x, *truth.x, 1e-9);
    const testing::PoseDiff d = testing::MaxDifference(f.pose, truth);
    EXPECT_LT(d.angle_deg, 1e-7) << "frame " << i;
    EXPECT_LT(d.length_m, 1e-9) << "frame " << i;
    // The closed form aligns the points along X too; the refinement keeps that.
    ASSERT_TRUE(f.pose_closed_form.has_value() && f.pose_closed_form->x.has_value());
    EXPECT_NEAR(*f.pose_closed_form->x, *truth.x, 1e-9);
  }
}

TEST(RefineGroundPoints, IsTheMaximumLikelihoodPoseThatPnpIterativeFinds) {
  // cv::solvePnP ITERATIVE minimises the same sum of squared reprojection errors, so the two
  // land on the same pose; IPPE, a closed form, does not, and the refinement must be at least as
  // good as it on average.
  const Simulation sim = SixPointDrive(100, 0.5, GroundFrame::kVehicle);
  RefineOptions options;
  options.pixel_sigma = 0.5;
  const Result refined = Refine(sim.dataset, options);
  OpenCvPnpOptions iterative, ippe;
  iterative.method = PnpMethod::kIterative;
  ippe.method = PnpMethod::kIppe;
  const Result pnp = SolveOpenCvPnp(sim.dataset, iterative);
  const Result closed = SolveOpenCvPnp(sim.dataset, ippe);
  ASSERT_EQ(refined.summary.ok, 100);
  ASSERT_EQ(pnp.summary.ok, 100);
  ASSERT_EQ(closed.summary.ok, 100);
  double worst_angle = 0.0, worst_length = 0.0, sq_refined = 0.0, sq_ippe = 0.0;
  for (size_t i = 0; i < 100; ++i) {
    const testing::PoseDiff d = testing::MaxDifference(refined.frames[i].pose, pnp.frames[i].pose);
    worst_angle = std::max(worst_angle, d.angle_deg);
    worst_length =
        std::max(worst_length,
                 std::max(d.length_m, std::abs(*refined.frames[i].pose.x - *pnp.frames[i].pose.x)));
    const GroundPose& truth = *sim.dataset.frames[i].truth;
    sq_refined += std::pow(PoseDifference(refined.frames[i].pose, truth).roll, 2);
    sq_ippe += std::pow(PoseDifference(closed.frames[i].pose, truth).roll, 2);
  }
  std::cout << "refined vs solvePnP ITERATIVE: worst " << worst_angle << " deg, " << worst_length
            << " m; roll RMSE refined " << std::sqrt(sq_refined / 100) << ", IPPE "
            << std::sqrt(sq_ippe / 100) << " deg\n";
  // Both stop at their solvers' tolerances (measured: 1.2e-5 deg, 8e-7 m apart at worst):
  // 1e-4 deg and 1e-5 m are three orders below the noise (0.1 deg, 6 mm), so a different
  // estimator (IPPE differs by ~0.05 deg) cannot pass.
  EXPECT_LT(worst_angle, 1e-4);
  EXPECT_LT(worst_length, 1e-5);
  EXPECT_LE(sq_refined, sq_ippe);
}

TEST(RefineGroundPoints, ReportsTheSigmaOfX) {
  // The points observe X, and the refinement says how well: its mean reported sigma against
  // the spread of its X errors over 1000 frames, within 10 % (an RMSE over 1000 frames has a
  // relative spread of ~2 %).
  const int n = 1000;
  const Simulation sim = SixPointDrive(n, 0.5, GroundFrame::kVehicle);
  RefineOptions options;
  options.pixel_sigma = 0.5;
  const Result refined = Refine(sim.dataset, options);
  ASSERT_EQ(refined.summary.ok, n);
  double sum_sigma = 0.0, sq_x = 0.0;
  for (int i = 0; i < n; ++i) {
    ASSERT_TRUE(refined.frames[i].sigma && refined.frames[i].sigma->x) << "frame " << i;
    sum_sigma += *refined.frames[i].sigma->x;
    sq_x += std::pow(
        *refined.frames[i].pose.x - sim.dataset.frames[i].truth->x.value_or(sim.dataset.camera_x),
        2);
  }
  const double ratio = (sum_sigma / n) / std::sqrt(sq_x / n);
  std::cout << "X: mean reported sigma / RMSE " << ratio << '\n';
  EXPECT_NEAR(ratio, 1.0, 0.1);
}

TEST(RefineGroundPoints, MountModelKeepsThemAsLines) {
  // The mount model has no per-frame X: the points are refined as the three lines they lie on.
  const Simulation sim = SixPointDrive(20, 0.0, GroundFrame::kVehicle);
  RefineOptions options;
  options.model = RefineModel::kMount;
  options.pixel_sigma = 0.5;
  const Result result = Refine(sim.dataset, options);
  ASSERT_EQ(result.summary.ok, 20);
  for (size_t i = 0; i < result.frames.size(); ++i) {
    EXPECT_FALSE(result.frames[i].pose.x.has_value());
    const testing::PoseDiff d =
        testing::MaxDifference(result.frames[i].pose, *sim.dataset.frames[i].truth);
    EXPECT_LT(d.angle_deg, 1e-6);
    EXPECT_LT(d.length_m, 1e-7);
  }
}

}  // namespace
}  // namespace groundcal
