// The refinement at the edges of its input (issue 11): frames whose observations cannot
// constrain them, datasets of which no frame can be seeded.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fixtures/worked_example.h"
#include "groundcal/pose.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "test_util.h"

namespace groundcal {
namespace {

std::vector<double> Distances() {
  std::vector<double> d;
  for (int k = 0; k < 20; ++k) d.push_back(2.0 + 18.0 * k / 19.0);
  return d;
}

// The worked example's camera and lanes, `frames` frames of its pose with 0.3 px of noise.
Dataset LanesDataset(int frames, uint64_t seed) {
  Dataset d;
  d.camera = fixtures::WorkedExampleCamera();
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = fixtures::WorkedExampleOffsets();
  d.line_sets.push_back(lanes);
  std::mt19937_64 rng(seed);
  for (int i = 0; i < frames; ++i) {
    const LineSetView view =
        testing::SyntheticView(testing::WorkedExampleK(), 640, 480, fixtures::WorkedExamplePose(),
                               "lanes", 0.0, lanes.offsets, Distances(), 0.3, &rng);
    Frame f;
    f.id = "f" + std::to_string(i);
    f.time = i / 10.0;
    for (size_t k = 0; k < view.points.size(); ++k) {
      f.lines.push_back({"lanes", static_cast<int>(k), view.points[k]});
    }
    f.truth = fixtures::WorkedExamplePose();
    d.frames.push_back(f);
  }
  return d;
}

std::string Written(const Result& result) {
  std::ostringstream out;
  WriteResult(result, out);
  return out.str();
}

TEST(RefineEdges, NoFrameSeededGivesEveryFrameFailedWithItsReason) {
  // No frame can be solved in closed form (two lines without a known lateral; a line whose
  // points coincide): Refine reports every frame failed with its reason, as SolveDataset does,
  // instead of throwing for the whole dataset.
  Dataset dataset = LanesDataset(3, 1);
  dataset.frames[0].lines.resize(2);
  dataset.frames[1].lines.resize(2);
  for (auto& p : dataset.frames[2].lines[1].points) p = dataset.frames[2].lines[1].points[0];
  for (const RefineModel model : {RefineModel::kPerFrame, RefineModel::kMount}) {
    RefineOptions options;
    options.model = model;
    Result result;
    ASSERT_NO_THROW(result = Refine(dataset, options, "d.json")) << RefineModelName(model);
    EXPECT_EQ(result.method, "refined");
    EXPECT_EQ(result.dataset, "d.json");
    ASSERT_EQ(result.frames.size(), 3u);
    EXPECT_EQ(result.summary.frames, 3);
    EXPECT_EQ(result.summary.ok, 0);
    EXPECT_EQ(result.summary.failed, 3);
    EXPECT_FALSE(result.mount.has_value());
    for (const FrameResult& f : result.frames) {
      EXPECT_FALSE(f.ok);
      EXPECT_NE(f.error.find("frame " + f.id), std::string::npos) << f.error;
      EXPECT_NE(f.error.find("not refined"), std::string::npos) << f.error;
    }
    for (int i : {0, 1}) {
      const std::string& e = result.frames[i].error;
      EXPECT_NE(e.find("known lateral"), std::string::npos) << e;
      EXPECT_NE(e.find("nothing seeds the refinement"), std::string::npos) << e;
    }
    EXPECT_NE(result.frames[2].error.find("coincide"), std::string::npos) << result.frames[2].error;
    EXPECT_NO_THROW(Written(result));
  }
}

// Every point of every line of frame `i` moved onto one pixel.
void CollapseFrame(Dataset* dataset, size_t i) {
  const Eigen::Vector2d p = dataset->frames[i].lines[0].points[5];
  for (LineObservation& line : dataset->frames[i].lines) {
    for (Eigen::Vector2d& q : line.points) q = p;
  }
}

TEST(RefineEdges, MountModelRefusesAFrameWhosePointsCoincide) {
  // The frame's lines all pass through that one pixel, which the mount model used to fit as the
  // vanishing point: the frame came out "ok" with a yaw far off and a tiny sigma, and it moved
  // the shared mount. It is failed with the closed form's reason and left out of the mount.
  Dataset dataset = LanesDataset(10, 2);
  CollapseFrame(&dataset, 3);
  Dataset without = dataset;
  without.frames.erase(without.frames.begin() + 3);
  RefineOptions options;
  options.model = RefineModel::kMount;
  const Result result = Refine(dataset, options);
  const Result reference = Refine(without, options);
  ASSERT_EQ(result.frames.size(), 10u);
  EXPECT_FALSE(result.frames[3].ok);
  EXPECT_NE(result.frames[3].error.find("frame f3"), std::string::npos) << result.frames[3].error;
  EXPECT_NE(result.frames[3].error.find("coincide"), std::string::npos) << result.frames[3].error;
  EXPECT_NE(result.frames[3].error.find("not refined"), std::string::npos)
      << result.frames[3].error;
  EXPECT_EQ(result.summary.ok, 9);
  EXPECT_EQ(result.summary.failed, 1);
  // The mount is the other frames' alone.
  ASSERT_TRUE(result.mount && reference.mount);
  const testing::PoseDiff d = testing::MaxDifference(*result.mount, *reference.mount);
  EXPECT_LT(d.angle_deg, 1e-9);
  EXPECT_LT(d.length_m, 1e-12);
  // The same with a temporal prior, which would seed it from its neighbours, in either model.
  for (const RefineModel model : {RefineModel::kPerFrame, RefineModel::kMount}) {
    RefineOptions smooth;
    smooth.model = model;
    smooth.temporal_sigma = {0.5, 0.5, 0.5, 0.01, 0.01};
    const Result r = Refine(dataset, smooth);
    EXPECT_FALSE(r.frames[3].ok) << RefineModelName(model);
    EXPECT_NE(r.frames[3].error.find("coincide"), std::string::npos) << r.frames[3].error;
    EXPECT_EQ(r.summary.ok, 9) << RefineModelName(model);
  }
  // The per-frame model refused it already (the closed form cannot seed it).
  EXPECT_FALSE(Refine(dataset).frames[3].ok);
}

TEST(RefineEdges, AFrameOfOneLineIsWeakNotDegenerate) {
  // One lane line of twenty points: the closed form cannot solve it, but in the mount model it
  // fixes the frame's heading and lateral about the mount; it is refined, and its sigma says
  // that its pitch is the body prior's (1 deg).
  Dataset dataset = LanesDataset(6, 3);
  dataset.frames[2].lines.erase(dataset.frames[2].lines.begin());
  dataset.frames[2].lines.resize(1);
  RefineOptions options;
  options.model = RefineModel::kMount;
  const Result result = Refine(dataset, options);
  ASSERT_TRUE(result.frames[2].ok) << result.frames[2].error;
  ASSERT_TRUE(result.frames[2].sigma.has_value());
  EXPECT_GT(result.frames[2].sigma->pitch, 0.5);
  EXPECT_LT(result.frames[0].sigma->pitch, 0.5);
  EXPECT_EQ(result.summary.ok, 6);
}

TEST(RefineEdges, ADegenerateLineSetOfARefinedFrameIsLeftOutWithAWarning) {
  // A second set whose three lines are one image line (the points of lane 0, three times) in a
  // frame that the lanes solve: the frame is refined from the lanes alone, and
  // says which set it left out and why.
  Dataset dataset = LanesDataset(4, 4);
  LineSet cross;
  cross.name = "cross";
  cross.direction_deg = 30.0;
  cross.offsets = {-1.0, 0.0, 1.0};
  dataset.line_sets.push_back(cross);
  for (int k = 0; k < 3; ++k) {
    dataset.frames[1].lines.push_back({"cross", k, dataset.frames[1].lines[0].points});
  }
  for (const RefineModel model : {RefineModel::kPerFrame, RefineModel::kMount}) {
    RefineOptions options;
    options.model = model;
    const Result result = Refine(dataset, options);
    ASSERT_TRUE(result.frames[1].ok) << result.frames[1].error;
    ASSERT_EQ(result.frames[1].warnings.size(), 1u) << RefineModelName(model);
    const std::string& w = result.frames[1].warnings[0];
    EXPECT_NE(w.find("line set cross"), std::string::npos) << w;
    EXPECT_NE(w.find("coincide"), std::string::npos) << w;
    EXPECT_NE(w.find("not used"), std::string::npos) << w;
    const testing::PoseDiff d =
        testing::MaxDifference(result.frames[1].pose, fixtures::WorkedExamplePose());
    EXPECT_LT(d.angle_deg, 0.5) << RefineModelName(model);
    EXPECT_TRUE(result.frames[0].warnings.empty());
    EXPECT_EQ(result.summary.ok, 4);
  }
}

TEST(RefineEdges, StraightDownSaysYawAndRollAreNotSeparable) {
  // A camera looking straight down at the lanes from 3 m: the refined frame says that only
  // roll - yaw is observed, and its result is written (no NaN in its sigma).
  GroundPose pose;
  pose.yaw = 12.0;
  pose.pitch = -90.0;
  pose.roll = 2.0;
  pose.height = 3.0;
  pose.lateral = 0.2;
  Dataset dataset = LanesDataset(0, 5);
  dataset.line_sets[0].offsets = {-1.0, 0.0, 1.0};
  std::vector<double> distances;
  for (double d = -3.0; d <= 3.0; d += 0.25) distances.push_back(d);
  std::mt19937_64 rng(5);
  for (int i = 0; i < 3; ++i) {
    const LineSetView view =
        testing::SyntheticView(testing::WorkedExampleK(), 640, 480, pose, "lanes", 0.0,
                               {-1.0, 0.0, 1.0}, distances, 0.3, &rng);
    Frame f;
    f.id = "f" + std::to_string(i);
    for (size_t k = 0; k < view.points.size(); ++k) {
      f.lines.push_back({"lanes", static_cast<int>(k), view.points[k]});
    }
    dataset.frames.push_back(f);
  }
  const Result result = Refine(dataset);
  ASSERT_EQ(result.summary.ok, 3);
  for (const FrameResult& f : result.frames) {
    EXPECT_NEAR(f.pose.pitch, -90.0, 0.5);
    EXPECT_NEAR(std::remainder(f.pose.roll - f.pose.yaw + 10.0, 360.0), 0.0, 0.5);
    bool said = false;
    for (const std::string& w : f.warnings)
      said = said || w.find("not separable") != std::string::npos;
    EXPECT_TRUE(said) << f.id;
  }
  EXPECT_NO_THROW(Written(result));
}

TEST(RefineEdges, TemporalPriorThroughStraightDown) {
  // A camera 3 m up nodding through the vertical, 0.04 deg a frame: with temporal priors on the
  // per-frame poses the refinement failed (the Euler angles' derivatives are 0/0 at the pole:
  // "Residual and Jacobian evaluation failed"); on the rotation's logarithm it goes through, and
  // smooths: closer to the truth than without the prior.
  GroundPose down;
  down.yaw = 12.0;
  down.pitch = -90.0;
  down.roll = 2.0;
  down.height = 3.0;
  down.lateral = 0.2;
  const GroundFromCamera base = GroundFromCamera::FromPose(down);
  Dataset dataset = LanesDataset(0, 6);
  dataset.line_sets[0].offsets = {-1.0, 0.0, 1.0};
  std::vector<double> distances;
  for (double d = -3.0; d <= 3.0; d += 0.25) distances.push_back(d);
  std::mt19937_64 rng(6);
  std::vector<Eigen::Matrix3d> truth;
  for (int k = 0; k < 21; ++k) {
    GroundFromCamera g = base;
    g.rotation =
        base.rotation * Eigen::AngleAxisd((-0.4 + 0.04 * k) * kDegToRad, Eigen::Vector3d::UnitX());
    truth.push_back(g.rotation);
    const LineSetView view =
        testing::SyntheticView(testing::WorkedExampleK(), 640, 480, g.ToPose(), "lanes", 0.0,
                               {-1.0, 0.0, 1.0}, distances, 0.3, &rng);
    Frame f;
    f.id = std::to_string(k);
    f.time = k / 10.0;
    for (size_t i = 0; i < view.points.size(); ++i) {
      f.lines.push_back({"lanes", static_cast<int>(i), view.points[i]});
    }
    dataset.frames.push_back(f);
  }
  const auto rms_error = [&](const Result& r) {
    double sum = 0.0;
    for (size_t k = 0; k < r.frames.size(); ++k) {
      const double e =
          RotationDifferenceDeg(GroundFromCamera::FromPose(r.frames[k].pose).rotation, truth[k]);
      sum += e * e;
    }
    return std::sqrt(sum / r.frames.size());
  };
  const Result plain = Refine(dataset);
  RefineOptions options;
  options.temporal_sigma = {0.5, 0.5, 0.5, 0.01, 0.01};
  Result smooth;
  ASSERT_NO_THROW(smooth = Refine(dataset, options));
  ASSERT_EQ(smooth.summary.ok, 21);
  ASSERT_EQ(plain.summary.ok, 21);
  std::cout << "rotation error RMS: " << rms_error(smooth) << " deg with the temporal prior, "
            << rms_error(plain) << " deg without\n";
  EXPECT_LT(rms_error(smooth), rms_error(plain));
  EXPECT_NO_THROW(Written(smooth));
}

}  // namespace
}  // namespace groundcal
