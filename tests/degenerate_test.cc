// Every degenerate input of geometry.md gives its error, never a number; the other frames of a
// dataset are still solved and no NaN reaches a result.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "groundcal/closed_form.h"
#include "groundcal/error.h"
#include "groundcal/projection.h"
#include "groundcal/result.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::WorkedExampleK;
using testing::WorkedExamplePose;

std::vector<double> Distances() {
  std::vector<double> d;
  for (double x = 2.0; x <= 20.0; x += 1.0) d.push_back(x);
  return d;
}

LineSetView GoodView(const GroundPose& pose = WorkedExamplePose(),
                     std::vector<double> offsets = {-1.22, 0.0, 1.22}) {
  std::mt19937_64 rng(1);
  return testing::SyntheticView(WorkedExampleK(), 640, 480, pose, "lanes", 0.0, offsets,
                                Distances(), 0.0, &rng);
}

// A dataset with the worked example's camera and no line sets or frames yet.
Dataset PaperCameraDataset() {
  Dataset dataset;
  dataset.camera.width = 640;
  dataset.camera.height = 480;
  dataset.camera.fx = dataset.camera.fy = 480;
  dataset.camera.cx = 320;
  dataset.camera.cy = 240;
  return dataset;
}

// Runs the solver and returns its error message ("" when it returned a pose).
std::string ErrorOf(const LineSetView& view, std::optional<double> lateral = std::nullopt) {
  try {
    SolveLineSet(WorkedExampleK(), view, 0.0, lateral);
  } catch (const DegenerateError& e) {
    return e.what();
  }
  return "";
}

TEST(Degenerate, FewerThanTwoLines) {
  LineSetView view = GoodView();
  view.points.resize(1);
  view.offsets.resize(1);
  EXPECT_NE(ErrorOf(view).find("fewer than two lines"), std::string::npos) << ErrorOf(view);
}

TEST(Degenerate, TwoLinesWithoutKnownLateral) {
  LineSetView view = GoodView();
  view.points.resize(2);
  view.offsets.resize(2);
  EXPECT_NE(ErrorOf(view).find("known lateral"), std::string::npos) << ErrorOf(view);
  EXPECT_EQ(ErrorOf(view, 0.3), "");  // with it, they solve
}

TEST(Degenerate, LineWithOnePointOrCoincidentPoints) {
  LineSetView view = GoodView();
  view.points[1].resize(1);
  EXPECT_NE(ErrorOf(view).find("at least two points"), std::string::npos) << ErrorOf(view);
  view = GoodView();
  for (auto& p : view.points[2]) p = view.points[2].front();
  EXPECT_NE(ErrorOf(view).find("coincide"), std::string::npos) << ErrorOf(view);
  // A vanishing point lets one point per line serve, but not a point on the vanishing point.
  view = GoodView();
  std::mt19937_64 rng(1);
  view = testing::SyntheticView(WorkedExampleK(), 640, 480, WorkedExamplePose(), "lanes", 0.0,
                                {-1.22, 0.0, 1.22}, {5.0}, 0.0, &rng, true, 1);
  EXPECT_EQ(ErrorOf(view), "");
  view.points[0] = {*view.vanishing_point};
  EXPECT_NE(ErrorOf(view).find("vanishing point"), std::string::npos) << ErrorOf(view);
}

TEST(Degenerate, EqualOrTooCloseOffsets) {
  LineSetView view = GoodView();
  view.offsets = {0.0, 0.0, 1.22};
  EXPECT_NE(ErrorOf(view).find("equal offsets"), std::string::npos) << ErrorOf(view);
  view = GoodView(WorkedExamplePose(), {0.0, 0.001, 0.002});
  ASSERT_EQ(view.points.size(), 3u);
  EXPECT_NE(ErrorOf(view).find("offsets span"), std::string::npos) << ErrorOf(view);
}

TEST(Degenerate, ImageLinesCoincide) {
  // Every line's points on one image line: no vanishing point can be found.
  LineSetView view = GoodView();
  for (auto& line : view.points) line = view.points[1];
  EXPECT_NE(ErrorOf(view).find("coincide"), std::string::npos) << ErrorOf(view);
}

TEST(Degenerate, NothingPassesCheirality) {
  // For exact data one of the two 180-degree twins always sees the points on the ground: any
  // three concurrent image lines are the image of some camera above the ground (even lines seen
  // from below the floor are, by a camera turned round). Cheirality decides between the twins
  // by the side of the vanishing point the points lie on. Points on both sides of it (here: each
  // line's points mirrored through the vanishing point, as a bad detector might report) leave
  // the twins at 50 % each; a caller that demands that every ray goes down gets an error.
  LineSetView view = GoodView();
  ASSERT_EQ(view.points.size(), 3u);
  const GroundFromCamera g = GroundFromCamera::FromPose(WorkedExamplePose());
  const Eigen::Vector3d v = VanishingPoint(WorkedExampleK(), g, Eigen::Vector3d::UnitX());
  const Eigen::Vector2d vp(v.x() / v.z(), v.y() / v.z());
  for (auto& line : view.points) {
    const size_t n = line.size();
    for (size_t k = 0; k < n; ++k) line.push_back(2.0 * vp - line[k]);
  }
  ClosedFormOptions strict;
  strict.min_cheirality_fraction = 1.0;
  try {
    SolveLineSet(WorkedExampleK(), view, 0.0, std::nullopt, strict);
    ADD_FAILURE() << "expected a cheirality error";
  } catch (const DegenerateError& e) {
    EXPECT_NE(std::string(e.what()).find("cheirality"), std::string::npos) << e.what();
  }
  // With most points on the ground side, the default test keeps the right twin.
  LineSetView mostly_good = GoodView();
  for (auto& line : mostly_good.points) line.push_back(2.0 * vp - line.back());
  const auto diff = testing::MaxDifference(
      SolveLineSet(WorkedExampleK(), mostly_good, 0.0, std::nullopt).Pose(), WorkedExamplePose());
  EXPECT_LT(diff.angle_deg, 1e-7);
}

TEST(Degenerate, SingularEquationEight) {
  // Equal B for all lines: the linear equation for T has no solution.
  EXPECT_THROW(
      RollTangentFromThreeLines(Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(-1.22, 0.0, 1.22)),
      DegenerateError);
}

TEST(Degenerate, SingleSetAcrossXDoesNotObserveLateral) {
  GroundPose pose = WorkedExamplePose();
  std::mt19937_64 rng(1);
  std::vector<double> across, along;
  for (double x = 2.0; x < 12.0; x += 1.0) across.push_back(-x);
  for (double d = -3.0; d <= 3.0; d += 0.5) along.push_back(d);
  const LineSetView view = testing::SyntheticView(WorkedExampleK(), 640, 480, pose, "across", 90.0,
                                                  across, along, 0.0, &rng);
  ASSERT_GE(view.points.size(), 3u);
  EXPECT_NE(ErrorOf(view).find("lateral"), std::string::npos) << ErrorOf(view);
}

TEST(Degenerate, OtherFramesStillSolvedAndNoNaNInTheResult) {
  Dataset dataset = PaperCameraDataset();
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = {-1.22, 0.0, 1.22};
  dataset.line_sets.push_back(lanes);
  const LineSetView view = GoodView();
  for (int i = 0; i < 4; ++i) {
    Frame f;
    f.id = "f" + std::to_string(i);
    for (size_t k = 0; k < view.points.size(); ++k) {
      f.lines.push_back({"lanes", static_cast<int>(k), view.points[k]});
    }
    dataset.frames.push_back(f);
  }
  dataset.frames[1].lines.resize(2);  // two lines, no lateral
  dataset.frames[2].lines[0].points = {dataset.frames[2].lines[0].points[0],
                                       dataset.frames[2].lines[0].points[0]};  // coincide
  const Result result = SolveDataset(dataset);
  ASSERT_EQ(result.frames.size(), 4u);
  EXPECT_TRUE(result.frames[0].ok);
  EXPECT_FALSE(result.frames[1].ok);
  EXPECT_NE(result.frames[1].error.find("frame f1"), std::string::npos);
  EXPECT_NE(result.frames[1].error.find("lanes"), std::string::npos) << result.frames[1].error;
  EXPECT_FALSE(result.frames[2].ok);
  EXPECT_NE(result.frames[2].error.find("coincide"), std::string::npos);
  EXPECT_TRUE(result.frames[3].ok);
  EXPECT_EQ(result.summary.ok, 2);
  EXPECT_EQ(result.summary.failed, 2);
  std::ostringstream out;
  WriteResult(result, out);
  EXPECT_EQ(out.str().find("nan"), std::string::npos);
  EXPECT_EQ(out.str().find("NaN"), std::string::npos);
}

TEST(Degenerate, AFailingLineSetOfASolvedFrameIsReported) {
  // A frame with two sets, one of which cannot be solved (its offsets span too little): the
  // frame is solved from the other, and the result says which set was left out and why.
  Dataset dataset = PaperCameraDataset();
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = {-1.22, 0.0, 1.22};
  LineSet copies = lanes;
  copies.name = "copies";
  copies.direction_deg = 30.0;
  copies.offsets = {0.5, 0.501, 0.502};  // distinct in the file, too close for the solver
  dataset.line_sets = {lanes, copies};
  const LineSetView good = GoodView();
  std::mt19937_64 rng(3);
  const LineSetView bad =
      testing::SyntheticView(WorkedExampleK(), 640, 480, WorkedExamplePose(), "copies", 30.0,
                             copies.offsets, Distances(), 0.0, &rng, false, 2, 400.0);
  ASSERT_EQ(bad.points.size(), 3u);
  Frame f;
  f.id = "f0";
  for (size_t k = 0; k < good.points.size(); ++k) {
    f.lines.push_back({"lanes", static_cast<int>(k), good.points[k]});
  }
  for (size_t k = 0; k < bad.points.size(); ++k) {
    f.lines.push_back({"copies", static_cast<int>(k), bad.points[k]});
  }
  dataset.frames.push_back(f);

  const Result result = SolveDataset(dataset);
  ASSERT_EQ(result.frames.size(), 1u);
  ASSERT_TRUE(result.frames[0].ok) << result.frames[0].error;
  ASSERT_EQ(result.frames[0].warnings.size(), 1u);
  const std::string& warning = result.frames[0].warnings[0];
  EXPECT_NE(warning.find("line set copies"), std::string::npos) << warning;
  EXPECT_NE(warning.find("min_offset_span"), std::string::npos) << warning;
  EXPECT_NE(warning.find("not used"), std::string::npos) << warning;
  const auto diff = testing::MaxDifference(result.frames[0].pose, WorkedExamplePose());
  EXPECT_LT(diff.angle_deg, 1e-7);
  EXPECT_LT(diff.length_m, 1e-9);

  // The warning is written and read back.
  std::ostringstream out;
  WriteResult(result, out);
  EXPECT_NE(out.str().find("\"warnings\""), std::string::npos);
  std::istringstream in(out.str());
  EXPECT_EQ(ReadResult(in).frames[0].warnings, result.frames[0].warnings);

  // A set the situation cannot use (two lines without a known lateral) is reported the same way.
  dataset.frames[0].lines.resize(good.points.size() + 2);
  const Result two_lines = SolveDataset(dataset);
  ASSERT_TRUE(two_lines.frames[0].ok);
  ASSERT_EQ(two_lines.frames[0].warnings.size(), 1u);
  EXPECT_NE(two_lines.frames[0].warnings[0].find("line set copies"), std::string::npos)
      << two_lines.frames[0].warnings[0];
}

// The error message of `f()`, "" when it returns.
template <typename F>
std::string DegenerateMessage(F f) {
  try {
    f();
  } catch (const DegenerateError& e) {
    return e.what();
  }
  return "";
}

TEST(Degenerate, LineAtInfinityIsNotNormalised) {
  // (0, 0, c) is the line at infinity: no direction in the image to scale by. It, the zero
  // vector and a non-finite line are refused with the reason, never turned into NaN.
  EXPECT_NE(DegenerateMessage([] {
              NormalizeLine(Eigen::Vector3d(0.0, 0.0, 2.0));
            }).find("line at infinity"),
            std::string::npos);
  EXPECT_NE(DegenerateMessage([] { NormalizeLine(Eigen::Vector3d::Zero()); }).find("zero"),
            std::string::npos);
  EXPECT_NE(DegenerateMessage([] {
              NormalizeLine(Eigen::Vector3d(std::nan(""), 1.0, 0.0));
            }).find("not finite"),
            std::string::npos);
  EXPECT_NE(DegenerateMessage([] {
              NormalizeLine(Eigen::Vector3d(1e-320, 0.0, 1.0));  // its scale underflows
            }).find("infinity"),
            std::string::npos);
  EXPECT_NE(DegenerateMessage([] {
              NormalizeLine(Eigen::Vector3d(1e-300, 0.0, 1e300));  // the scaled line overflows
            }).find("infinity"),
            std::string::npos);
  // Ordinary lines keep their scaling (l0^2 + l1^2 = 1, l1 >= 0).
  EXPECT_TRUE(testing::MatrixNear(NormalizeLine(Eigen::Vector3d(0.0, -2.0, 4.0)),
                                  Eigen::Vector3d(0.0, 1.0, -2.0), 0.0));
  // The image of a ground line in the camera's focal plane is the line at infinity: a camera
  // looking along +Y (level, image x along +X; exact numbers) has the plane Y = lateral there,
  // and the line along X at that offset in it.
  GroundFromCamera left;
  left.rotation << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // columns: camera x, y, z in G
  left.translation = Eigen::Vector3d(0.0, 0.3, 0.6);
  const std::string why = DegenerateMessage(
      [&] { ImageOfGroundLine(WorkedExampleK(), left, Eigen::Vector3d::UnitX(), 0.3); });
  EXPECT_NE(why.find("line at infinity"), std::string::npos) << why;
  // A metre further away it is an ordinary line (a row of the image).
  EXPECT_EQ(DegenerateMessage(
                [&] { ImageOfGroundLine(WorkedExampleK(), left, Eigen::Vector3d::UnitX(), 1.3); }),
            "");
}

TEST(Degenerate, BadOptionsAreRefused) {
  ClosedFormOptions options;
  options.min_cheirality_fraction = 0.0;
  EXPECT_THROW(options.Check(), InputError);
  EXPECT_THROW(ParseSituation("f"), InputError);
  EXPECT_THROW(ParseMultiSetMode("some"), InputError);
}

}  // namespace
}  // namespace groundcal
