// The closed form, noise-free, for every situation of the paper (a-e) over random poses, plus
// the pieces that the frame-level solver is made of.
#include "groundcal/closed_form.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fixtures/worked_example.h"
#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "groundcal/height_from_row.h"
#include "groundcal/projection.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::MaxDifference;
using testing::RandomPose;

constexpr int kPoses = 500;
constexpr double kAngleTol = 1e-7;   // deg
constexpr double kLengthTol = 1e-9;  // m

CameraIntrinsics PaperCamera() { return fixtures::WorkedExampleCamera(); }

const std::vector<double> kOffsets = {-1.22, 0.0, 1.22};
const std::vector<double> kDistances = [] {
  std::vector<double> d;
  for (double x = 1.0; x <= 60.0; x += 1.5) d.push_back(x);
  return d;
}();

Dataset EmptyDataset(const CameraIntrinsics& camera) {
  Dataset d;
  d.camera = camera;
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = kOffsets;
  d.line_sets.push_back(lanes);
  return d;
}

// A frame seeing the lanes through `pose`; raw pixels (distorted with the dataset's camera).
Frame MakeFrame(const Dataset& dataset, const GroundPose& pose, const std::string& id,
                bool vanishing_point, int points_per_line, bool with_lateral) {
  std::mt19937_64 unused;
  const LineSetView view =
      testing::SyntheticView(dataset.camera.K(), dataset.camera.width, dataset.camera.height, pose,
                             "lanes", 0.0, kOffsets, kDistances, 0.0, &unused, vanishing_point,
                             /*min_points=*/vanishing_point ? 1 : 2,
                             // OpenCV's distortion polynomial is only valid near the image.
                             /*margin=*/dataset.camera.HasDistortion() ? 0.0 : 400.0);
  Frame f;
  f.id = id;
  for (size_t k = 0; k < view.points.size(); ++k) {
    LineObservation obs;
    obs.set = "lanes";
    obs.index = static_cast<int>(std::find(kOffsets.begin(), kOffsets.end(), view.offsets[k]) -
                                 kOffsets.begin());
    // Spread the points we keep over the visible stretch of the line.
    const auto& pts = view.points[k];
    const int keep = std::min<int>(points_per_line, pts.size());
    for (int i = 0; i < keep; ++i) {
      obs.points.push_back(pts[keep == 1 ? pts.size() / 2 : i * (pts.size() - 1) / (keep - 1)]);
    }
    obs.points = DistortPixels(dataset.camera, obs.points);
    f.lines.push_back(obs);
  }
  if (vanishing_point) {
    f.vanishing_points.push_back({"lanes", DistortPixel(dataset.camera, *view.vanishing_point)});
  }
  if (with_lateral) f.lateral = pose.lateral;
  f.truth = pose;
  return f;
}

// Six ground points, the paper's double rectangle: two X distances on each of three lines.
Frame MakeSixPointFrame(const Dataset& dataset, const GroundPose& pose, const std::string& id) {
  const GroundFromCamera g = GroundFromCamera::FromPose(pose);
  Frame f;
  f.id = id;
  // Far enough ahead that steep and shallow cameras both see the points.
  const double near = 4.0 * pose.height, far = 8.0 * pose.height;
  for (double y : kOffsets) {
    for (double x : {near, far}) {
      const auto p = ProjectGroundPoint(dataset.camera.K(), g, Eigen::Vector2d(x, y));
      if (p) f.ground_points.push_back({Eigen::Vector2d(x, y), DistortPixel(dataset.camera, *p)});
    }
  }
  f.truth = pose;
  return f;
}

struct Case {
  Situation situation;
  bool vanishing_point;
  int points_per_line;
  bool lateral;
};

void ExpectRoundTrip(const Case& c, const CameraIntrinsics& camera, double angle_tol,
                     double length_tol, uint64_t seed) {
  Dataset dataset = EmptyDataset(camera);
  std::mt19937_64 rng(seed);
  // Poses whose image does not show enough lines (a camera rolled so that one line leaves the
  // image) are drawn again: they test visibility, not the solver.
  const size_t lines_needed = c.lateral ? 2 : 3;
  int redrawn = 0;
  while (dataset.frames.size() < static_cast<size_t>(kPoses)) {
    const GroundPose pose = RandomPose(rng);
    const std::string id = std::to_string(dataset.frames.size());
    Frame frame = c.situation == Situation::kE ? MakeSixPointFrame(dataset, pose, id)
                                               : MakeFrame(dataset, pose, id, c.vanishing_point,
                                                           c.points_per_line, c.lateral);
    if (c.situation != Situation::kE && frame.lines.size() < lines_needed) {
      ++redrawn;
      continue;
    }
    // A dataset holds pixels at most one image size outside the image (Frame::Check, which
    // SolveDataset applies); the markers of a steep or rolled camera can land further out.
    try {
      frame.Check(dataset);
    } catch (const InputError&) {
      ++redrawn;
      continue;
    }
    dataset.frames.push_back(std::move(frame));
  }
  EXPECT_LT(redrawn, kPoses / 5) << redrawn << " redrawn";
  ClosedFormOptions options;
  options.situation = c.situation;
  const Result result = SolveDataset(dataset, options);
  ASSERT_EQ(result.frames.size(), dataset.frames.size());
  double worst_angle = 0, worst_length = 0;
  for (size_t i = 0; i < result.frames.size(); ++i) {
    const FrameResult& fr = result.frames[i];
    ASSERT_TRUE(fr.ok) << "frame " << fr.id << ": " << fr.error;
    const auto diff = MaxDifference(fr.pose, *dataset.frames[i].truth);
    worst_angle = std::max(worst_angle, diff.angle_deg);
    worst_length = std::max(worst_length, diff.length_m);
    EXPECT_LT(diff.angle_deg, angle_tol) << "frame " << fr.id;
    EXPECT_LT(diff.length_m, length_tol) << "frame " << fr.id;
  }
  std::cout << "situation " << SituationName(c.situation) << ": worst " << worst_angle << " deg, "
            << worst_length << " m over " << kPoses << " poses\n";
}

TEST(ClosedFormRoundTrip, SituationA_ThreeLinesAndVanishingPoint_OnePointPerLine) {
  ExpectRoundTrip({Situation::kA, true, 1, false}, PaperCamera(), kAngleTol, kLengthTol, 1);
}

TEST(ClosedFormRoundTrip, SituationB_ThreeLinesTwoPointsEach) {
  ExpectRoundTrip({Situation::kB, false, 2, false}, PaperCamera(), kAngleTol, kLengthTol, 2);
}

TEST(ClosedFormRoundTrip, SituationB_ManyPointsPerLine) {
  ExpectRoundTrip({Situation::kB, false, 20, false}, PaperCamera(), kAngleTol, kLengthTol, 3);
}

TEST(ClosedFormRoundTrip, SituationC_TwoLinesVanishingPointKnownLateral) {
  ExpectRoundTrip({Situation::kC, true, 1, true}, PaperCamera(), kAngleTol, kLengthTol, 4);
}

TEST(ClosedFormRoundTrip, SituationD_TwoLinesKnownLateral) {
  ExpectRoundTrip({Situation::kD, false, 2, true}, PaperCamera(), kAngleTol, kLengthTol, 5);
}

TEST(ClosedFormRoundTrip, SituationE_SixPoints) {
  ExpectRoundTrip({Situation::kE, false, 0, false}, PaperCamera(), kAngleTol, kLengthTol, 6);
}

TEST(ClosedFormRoundTrip, AutoPicksTheRichestSituation) {
  ExpectRoundTrip({Situation::kAuto, true, 5, false}, PaperCamera(), kAngleTol, kLengthTol, 7);
}

TEST(ClosedFormRoundTrip, WithLensDistortion) {
  CameraIntrinsics camera =
      ReadOpenCvIntrinsics("/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml");
  // Raw pixels distorted with opencv-doc's lens, undistorted by OpenCV's iteration run to
  // convergence: as exact as without distortion.
  ExpectRoundTrip({Situation::kB, false, 10, false}, camera, kAngleTol, kLengthTol, 8);
}

TEST(ClosedForm, ManyLinesAndAnyDirection) {
  const Eigen::Matrix3d K = PaperCamera().K();
  std::mt19937_64 rng(11);
  for (int i = 0; i < 200; ++i) {
    GroundPose pose = RandomPose(rng);
    const double direction = std::uniform_real_distribution<double>(-60.0, 60.0)(rng);
    // The line set turned by `direction`, seen by a camera turned the same way.
    pose.yaw += direction;
    const LineSetView view = testing::SyntheticView(K, 640, 480, pose, "set", direction,
                                                    {-2.0, -1.1, -0.3, 0.4, 1.5, 2.2}, kDistances,
                                                    0.0, &rng, false, 2, 400.0);
    ASSERT_GE(view.points.size(), 3u);
    const double camera_x = 0.0;
    const ClosedFormSolution s = SolveLineSet(K, view, camera_x, std::nullopt);
    const auto diff = MaxDifference(s.Pose(), pose);
    EXPECT_LT(diff.angle_deg, kAngleTol) << "pose " << i;
    EXPECT_LT(diff.length_m, kLengthTol) << "pose " << i;
  }
}

TEST(ClosedForm, FloorGridObservesX) {
  // Two sets at right angles (a floor grid) fix the camera's X as well.
  const Eigen::Matrix3d K = PaperCamera().K();
  std::mt19937_64 rng(12);
  for (MultiSetMode mode : {MultiSetMode::kAll, MultiSetMode::kBest}) {
    for (int i = 0; i < 100; ++i) {
      GroundPose pose = RandomPose(rng);
      pose.x = std::uniform_real_distribution<double>(-0.5, 0.5)(rng);
      const std::vector<double> along = {-1.2, -0.6, 0.0, 0.6, 1.2};
      std::vector<double> across;
      // Lines across X (direction 90 deg, w = -X): offset -x is the line X = x.
      for (double x = 1.2; x < 30; x += 0.6) across.push_back(-x);
      std::vector<double> distances;
      for (double d = -10; d <= 10; d += 0.5) distances.push_back(d);
      LineSetView a = testing::SyntheticView(K, 640, 480, pose, "along", 0.0, along, kDistances,
                                             0.0, &rng, false, 2, 400.0);
      LineSetView b = testing::SyntheticView(K, 640, 480, pose, "across", 90.0, across, distances,
                                             0.0, &rng, false, 2, 400.0);
      ASSERT_GE(a.points.size(), 3u);
      ASSERT_GE(b.points.size(), 3u);
      ClosedFormOptions options;
      options.multi_set = mode;
      const ClosedFormSolution s = SolveLineSets(K, {a, b}, 0.0, std::nullopt, options);
      ASSERT_TRUE(s.x_observed);
      const GroundPose est = s.Pose();
      const auto diff = MaxDifference(est, pose);
      EXPECT_LT(diff.angle_deg, kAngleTol) << "pose " << i;
      EXPECT_LT(diff.length_m, kLengthTol) << "pose " << i;
      EXPECT_NEAR(*est.x, *pose.x, kLengthTol) << "pose " << i;
    }
  }
}

TEST(ClosedForm, SideLookingCameraWithParallelImageLines) {
  // A camera turned 90 deg to the left sees lines along X as parallel image lines (vanishing
  // point at infinity). geometry.md lists this as degenerate, but the closed form in normalised
  // homogeneous coordinates solves it exactly: only the pixel of the vanishing point is at
  // infinity, not the vanishing direction.
  const Eigen::Matrix3d K = PaperCamera().K();
  GroundPose pose{90.0, -25.0, 3.0, 1.2, -2.5, {}};
  std::vector<double> distances;
  for (double d = -8; d <= 8; d += 0.5) distances.push_back(d);
  std::mt19937_64 rng(13);
  const LineSetView view = testing::SyntheticView(K, 640, 480, pose, "lanes", 0.0,
                                                  {-1.22, 0.0, 1.22}, distances, 0.0, &rng);
  ASSERT_EQ(view.points.size(), 3u);
  const auto diff = MaxDifference(SolveLineSet(K, view, 0.0, std::nullopt).Pose(), pose);
  EXPECT_LT(diff.angle_deg, kAngleTol);
  EXPECT_LT(diff.length_m, kLengthTol);
}

// A dataset of one frame that sees the lanes through `pose` from `height` m up, a camera looking
// down at them: points 3 m either side of the camera's foot.
Dataset LookingDown(const GroundPose& pose) {
  Dataset dataset = EmptyDataset(PaperCamera());
  dataset.line_sets[0].offsets = {-1.0, 0.0, 1.0};
  std::vector<double> distances;
  for (double d = -3.0; d <= 3.0; d += 0.25) distances.push_back(d);
  std::mt19937_64 unused;
  const LineSetView view = testing::SyntheticView(dataset.camera.K(), 640, 480, pose, "lanes", 0.0,
                                                  {-1.0, 0.0, 1.0}, distances, 0.0, &unused);
  Frame f;
  f.id = "down";
  for (size_t k = 0; k < view.points.size(); ++k) {
    f.lines.push_back({"lanes", static_cast<int>(k), view.points[k]});
  }
  dataset.frames.push_back(f);
  return dataset;
}

TEST(ClosedForm, StraightDownSaysYawAndRollAreNotSeparable) {
  // At pitch -90 deg, yaw and roll turn the camera about one (vertical) axis: the rotation is
  // solved, but only roll - yaw is observed, and the split that the angles show is arbitrary.
  // The frame says so in its warnings, with the combination; a camera well off the vertical
  // has no such warning.
  for (const double pitch : {-90.0, -89.995}) {
    GroundPose pose;
    pose.yaw = 12.0;
    pose.pitch = pitch;
    pose.roll = 2.0;
    pose.height = 3.0;
    pose.lateral = 0.2;
    const Dataset dataset = LookingDown(pose);
    ASSERT_EQ(dataset.frames[0].lines.size(), 3u);
    const Result result = SolveDataset(dataset);
    ASSERT_TRUE(result.frames[0].ok) << result.frames[0].error;
    const GroundPose& est = result.frames[0].pose;
    EXPECT_NEAR(est.pitch, pitch, 1e-6);
    EXPECT_NEAR(std::remainder(est.roll - est.yaw - (pose.roll - pose.yaw), 360.0), 0.0, 1e-6);
    EXPECT_NEAR(est.height, 3.0, 1e-9);
    ASSERT_EQ(result.frames[0].warnings.size(), 1u) << "pitch " << pitch;
    const std::string& w = result.frames[0].warnings[0];
    EXPECT_NE(w.find("straight down"), std::string::npos) << w;
    EXPECT_NE(w.find("not separable"), std::string::npos) << w;
    EXPECT_NE(w.find("roll - yaw = -10.000"), std::string::npos) << w;
  }
  GroundPose tilted;
  tilted.yaw = 5.0;
  tilted.pitch = -60.0;
  tilted.roll = 1.0;
  tilted.height = 3.0;
  const Result fine = SolveDataset(LookingDown(tilted));
  ASSERT_TRUE(fine.frames[0].ok) << fine.frames[0].error;
  EXPECT_TRUE(fine.frames[0].warnings.empty());
}

TEST(ClosedForm, YawRollWarningNearBothPoles) {
  GroundPose pose;
  pose.yaw = 5.0;
  pose.roll = 1.0;
  pose.height = 3.0;
  pose.pitch = -89.0;
  EXPECT_EQ(YawRollWarning(pose), "");
  pose.pitch = -89.7;
  EXPECT_NE(YawRollWarning(pose).find("roll - yaw = -4.000"), std::string::npos)
      << YawRollWarning(pose);
  // Looking up (never at a road, but the same singularity) observes roll + yaw.
  pose.pitch = 90.0;
  EXPECT_NE(YawRollWarning(pose).find("roll + yaw = 6.000"), std::string::npos)
      << YawRollWarning(pose);
}

TEST(ClosedForm, PaperEquation8MatchesTheProjectiveForm) {
  // Three lines: the tangent of the roll about the vanishing direction from the paper's eq. (8)
  // equals the one the solver's projective map implies.
  const Eigen::Matrix3d K = PaperCamera().K();
  std::mt19937_64 rng(14);
  for (int i = 0; i < 100; ++i) {
    const GroundPose pose = RandomPose(rng);
    const GroundFromCamera g = GroundFromCamera::FromPose(pose);
    const Eigen::Vector3d d = g.rotation.transpose() * Eigen::Vector3d::UnitX();
    Eigen::Vector3d e1 = d.cross(Eigen::Vector3d::UnitY()).normalized();
    const Eigen::Vector3d e2 = d.cross(e1);
    Eigen::Vector3d B, a;
    for (int k = 0; k < 3; ++k) {
      a[k] = kOffsets[k];
      const Eigen::Vector3d n =
          K.transpose() * ImageOfGroundLine(K, g, Eigen::Vector3d::UnitX(), kOffsets[k]);
      B[k] = n.dot(e2) / n.dot(e1);
    }
    const Eigen::Vector3d r_y = g.rotation.transpose() * Eigen::Vector3d::UnitY();
    const double gamma = std::atan2(r_y.dot(e2), r_y.dot(e1));
    const double t = RollTangentFromThreeLines(B, a);
    EXPECT_NEAR(std::atan(t), std::atan(std::tan(gamma)), 1e-9) << "pose " << i;
  }
}

TEST(ClosedForm, HeightFromRowOverRandomPoses) {
  const Eigen::Matrix3d K = PaperCamera().K();
  std::mt19937_64 rng(15);
  int skipped = 0;
  for (int i = 0; i < kPoses; ++i) {
    const GroundPose pose = RandomPose(rng);
    const GroundFromCamera g = GroundFromCamera::FromPose(pose);
    // A row well below the horizon, crossed by the outer lines.
    const Eigen::Vector3d left = ImageOfGroundLine(K, g, Eigen::Vector3d::UnitX(), 1.22);
    const Eigen::Vector3d right = ImageOfGroundLine(K, g, Eigen::Vector3d::UnitX(), -1.22);
    const auto on_left = ProjectGroundPoint(K, g, Eigen::Vector2d(4.0 * pose.height, 1.22));
    ASSERT_TRUE(on_left.has_value());
    // The row through a point of the left line crosses the right line in front of the camera
    // unless roll tilts the right line's image past the row; such poses are skipped.
    const Eigen::Vector2d pa = RowCrossing(left, on_left->y());
    const Eigen::Vector2d pb = RowCrossing(right, on_left->y());
    if (!BackProjectToGround(K, g, pb)) {
      ++skipped;
      continue;
    }
    const HeightFromRowResult h =
        HeightFromRow(K, g.rotation, Eigen::Vector3d::UnitX(), pa, 1.22, pb, -1.22);
    EXPECT_NEAR(h.height, pose.height, kLengthTol) << "pose " << i;
    EXPECT_NEAR(h.lateral, pose.lateral, kLengthTol) << "pose " << i;
  }
  EXPECT_LT(skipped, kPoses / 10);
  // Pixels above the horizon are refused, not turned into a number.
  const GroundFromCamera g = GroundFromCamera::FromPose(testing::WorkedExamplePose());
  EXPECT_THROW(HeightFromRow(K, g.rotation, Eigen::Vector3d::UnitX(), Eigen::Vector2d(100, 50),
                             1.22, Eigen::Vector2d(500, 50), 0.0),
               DegenerateError);
}

}  // namespace
}  // namespace groundcal
