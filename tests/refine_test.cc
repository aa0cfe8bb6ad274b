// The Ceres refinement: exactness without noise, statistical efficiency against the
// Cramer-Rao bound with pixel noise and outliers, the uncertainty it reports, and its errors.
#include "groundcal/refine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "groundcal/closed_form.h"
#include "groundcal/error.h"
#include "groundcal/metrics.h"
#include "groundcal/projection.h"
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
  d.camera.width = 640;
  d.camera.height = 480;
  d.camera.fx = d.camera.fy = 480;
  d.camera.cx = 320;
  d.camera.cy = 240;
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
