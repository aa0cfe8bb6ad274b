// The detector (detect.h): a target's dataset line sets, image conversion, and detection on
// rendered frames (render_road: exact truth) and on opencv-doc's chessboard photographs.
#include "groundcal/detect.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/circular.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/projection.h"
#include "groundcal/refine.h"
#include "groundcal/render.h"
#include "groundcal/simulator.h"
#include "groundcal/target.h"
#include "test_util.h"

namespace groundcal {
namespace {

namespace fs = std::filesystem;
using testing::SourcePath;

Target RoadTarget() {
  Target target;
  TargetLineSet set;
  set.set.name = "lanes";
  set.set.offsets = {-5.25, -1.75, 1.75, 5.25};
  set.marking_width = 0.15;
  target.line_sets.push_back(set);
  return target;
}

TEST(DetectionLineSets, AMarkingIsItsEdgesAndCentreAndAnEdgeOrThinLineIsOne) {
  Target target = RoadTarget();
  target.line_sets[0].lines.resize(4);
  target.line_sets[0].lines[3].marking = Marking::kEdge;
  target.line_sets[0].lines[3].marking_width = 0.0;
  target.line_sets[0].lines[2].marking_width = 0.0;
  const std::vector<DetectionLineSet> sets = DetectionLineSets(target);
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(sets[0].set.name, "lanes");
  EXPECT_EQ(sets[0].set.offsets,
            (std::vector<double>{-5.325, -5.25, -5.175, -1.825, -1.75, -1.675, 1.75, 5.25}));
  ASSERT_EQ(sets[0].lines.size(), 8u);
  EXPECT_EQ(sets[0].lines[0].side, EdgeSide::kLower);
  EXPECT_EQ(sets[0].lines[1].side, EdgeSide::kLine);
  EXPECT_EQ(sets[0].lines[2].side, EdgeSide::kUpper);
  EXPECT_EQ(sets[0].lines[2].target_line, 0u);
  EXPECT_EQ(sets[0].lines[6].side, EdgeSide::kLine);
  EXPECT_EQ(sets[0].lines[6].kind.marking_width, 0.0);
  EXPECT_EQ(sets[0].lines[7].kind.marking, Marking::kEdge);
  // A painted marking is off as a whole (its width is exact): its three lines are one group.
  EXPECT_EQ(sets[0].set.offset_groups, (std::vector<std::vector<int>>{{0, 1, 2}, {3, 4, 5}}));
}

TEST(DetectionLineSets, MarkingsThatTouchAreRefused) {
  Target target = RoadTarget();
  target.line_sets[0].set.offsets = {0.0, 0.15, 3.0};
  try {
    DetectionLineSets(target, "t.json");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.json: line_sets[0]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("markings that touch or overlap"), std::string::npos);
  }
}

TEST(DetectionLineSets, AChessboardIsItsRowsAndColumns) {
  Target target;
  target.chessboard = TargetChessboard{9, 6, 0.025};
  const std::vector<DetectionLineSet> sets = DetectionLineSets(target);
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[0].set.name, "rows");
  EXPECT_EQ(sets[0].set.offsets.size(), 6u);
  EXPECT_EQ(sets[1].set.name, "columns");
  EXPECT_EQ(sets[1].set.offsets.size(), 9u);
}

TEST(ToGrey8, SixteenBitsAndFourChannelsAreRead) {
  cv::Mat sixteen(4, 5, CV_16UC1, cv::Scalar(257 * 200));
  cv::Mat grey = ToGrey8(sixteen);
  EXPECT_EQ(grey.type(), CV_8UC1);
  EXPECT_EQ(grey.at<std::uint8_t>(2, 3), 200);
  cv::Mat bgra(4, 5, CV_8UC4, cv::Scalar(100, 100, 100, 7));
  grey = ToGrey8(bgra);
  EXPECT_EQ(grey.type(), CV_8UC1);
  EXPECT_EQ(grey.at<std::uint8_t>(1, 1), 100);
  cv::Mat floats(4, 5, CV_32FC1, cv::Scalar(0.5));
  EXPECT_THROW(ToGrey8(floats, "x.tif"), InputError);
  cv::Mat two(4, 5, CV_8UC2);
  EXPECT_THROW(ToGrey8(two), InputError);
}

TEST(Detector, AnImageOfAnotherSizeIsRefusedWithBothSizes) {
  const Dataset header = ReadDatasetFile(SourcePath("datasets/examples/undulating_road.json"));
  const Detector detector(header.camera, RoadTarget());
  const cv::Mat image(100, 120, CV_8UC1, cv::Scalar(0));
  try {
    detector.Detect(image, "000007");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "frame 000007: the image is 120x100, the camera's " +
                                         std::to_string(header.camera.width) + "x" +
                                         std::to_string(header.camera.height));
  }
}

// render_road (datasets/scenarios/): four lanes, two dashed, 1280x720 with distortion, blur
// 0.8 px, noise 2.5, JPEG 90; rendered once for the tests below.
class RenderedRoad : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new fs::path(fs::temp_directory_path() /
                           ("groundcal_detect_test_" + std::to_string(::getpid())));
    fs::remove_all(*folder_);
    const Scenario scenario = ReadScenarioFile(SourcePath("datasets/scenarios/render_road.json"));
    RenderScenario(scenario, folder_->string());
    rendered_ = new Dataset(ReadDatasetFile((*folder_ / "dataset.json").string()));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*folder_);
    delete folder_;
    delete rendered_;
  }
  static cv::Mat Image(const Frame& frame) {
    return cv::imread((*folder_ / *frame.image).string(), cv::IMREAD_UNCHANGED);
  }
  static fs::path* folder_;
  static Dataset* rendered_;
};
fs::path* RenderedRoad::folder_ = nullptr;
Dataset* RenderedRoad::rendered_ = nullptr;

TEST_F(RenderedRoad, EveryFrameHasEveryEdgeAndTheClosedFormIsNearTheTruth) {
  const Target target = ReadTargetFile(SourcePath("datasets/targets/render_road.json"));
  const Detector detector(rendered_->camera, target);
  const Dataset header = detector.DatasetHeader();
  ASSERT_EQ(header.line_sets.size(), 1u);
  ASSERT_EQ(header.line_sets[0].offsets.size(), 12u);
  ASSERT_GE(rendered_->frames.size(), 4u);
  for (const Frame& truth : rendered_->frames) {
    const FrameDetection d = detector.Detect(Image(truth), truth.id);
    ASSERT_FALSE(d.frame.rejected) << truth.id << ": " << *d.frame.rejected;
    std::set<int> indices;
    for (const LineObservation& line : d.frame.lines) {
      indices.insert(line.index);
      EXPECT_GE(line.points.size(), 30u) << truth.id << " line " << line.index;
    }
    // Both edges of every marking (lines 0, 2, 3, 5, ...), no centre: 15 cm paint is resolved.
    EXPECT_EQ(indices, (std::set<int>{0, 2, 3, 5, 6, 8, 9, 11})) << truth.id;
    ASSERT_TRUE(d.vanishing_rays[0]);
    const GroundPose pose = SolveFrame(header, d.frame).pose.ToPose();
    EXPECT_NEAR(pose.yaw, truth.truth->yaw, 0.05) << truth.id;
    EXPECT_NEAR(pose.pitch, truth.truth->pitch, 0.05) << truth.id;
    EXPECT_NEAR(pose.roll, truth.truth->roll, 0.05) << truth.id;
    EXPECT_NEAR(pose.height / truth.truth->height, 1.0, 0.003) << truth.id;
  }
}

// The signed distances of a frame's detected edge points (undistorted) to the true image of
// their edge, added up: signed towards increasing offset, so that an outward bias of both edges
// would show (the side of a ground point half a metre beyond the edge, 20 m ahead).
void AddEdgeErrors(const Dataset& header, const GroundFromCamera& pose, const Frame& frame,
                   double* sum, double* sum_squares, std::size_t* count) {
  const LineSet& set = header.line_sets[0];
  for (const LineObservation& line : frame.lines) {
    const Eigen::Vector3d image =
        ImageOfGroundLine(header.camera.K(), pose, set.Direction(), set.offsets[line.index]);
    const std::optional<Eigen::Vector2d> beyond = ProjectGroundPoint(
        header.camera.K(), pose,
        Eigen::Vector2d(pose.translation.x() + 20.0, set.offsets[line.index] + 0.5));
    ASSERT_TRUE(beyond);
    const double sign = SignedDistanceToLine(image, *beyond) > 0 ? 1.0 : -1.0;
    for (const Eigen::Vector2d& p : UndistortPixels(header.camera, line.points)) {
      const double e = sign * SignedDistanceToLine(image, p);
      *sum += e;
      *sum_squares += e * e;
      ++*count;
    }
  }
}

// Under perspective a marking's centre is not the midpoint of its edges, so each edge is a line
// at o +- w/2: its detected points against the true image of that edge (undistorted), signed,
// over every point of every frame.
TEST_F(RenderedRoad, EdgePointsAreUnbiased) {
  const Target target = ReadTargetFile(SourcePath("datasets/targets/render_road.json"));
  const Detector detector(rendered_->camera, target);
  const Dataset header = detector.DatasetHeader();
  double sum = 0.0, sum_squares = 0.0;
  std::size_t count = 0;
  for (const Frame& truth : rendered_->frames) {
    const FrameDetection d = detector.Detect(Image(truth), truth.id);
    const GroundFromCamera pose = GroundFromCamera::FromPose(*truth.truth, header.camera_x);
    AddEdgeErrors(header, pose, d.frame, &sum, &sum_squares, &count);
  }
  ASSERT_GT(count, 1000u);
  const double mean = sum / count, rms = std::sqrt(sum_squares / count);
  std::printf("edge points: %zu, mean signed error %.4f px, RMS %.4f px\n", count, mean, rms);
  EXPECT_LT(std::abs(mean), 0.05);
  EXPECT_LT(rms, 0.5);
}

// Each frame searched in bands near the one before (DetectNear, as `detect` does on a sequence):
// the band search is taken, it finds the lines the whole-image search finds, and its pose is as
// near the truth.
TEST_F(RenderedRoad, TheBandSearchFindsWhatTheWholeImageSearchFinds) {
  const Target target = ReadTargetFile(SourcePath("datasets/targets/render_road.json"));
  const Detector detector(rendered_->camera, target);
  FrameDetection previous = detector.Detect(Image(rendered_->frames[0]), "000000");
  ASSERT_FALSE(previous.frame.rejected);
  for (std::size_t k = 1; k < rendered_->frames.size(); ++k) {
    const Frame& truth = rendered_->frames[k];
    const cv::Mat image = Image(truth);
    const FrameDetection whole = detector.Detect(image, truth.id);
    FrameDetection near = detector.DetectNear(image, truth.id, previous);
    ASSERT_FALSE(near.frame.rejected) << truth.id << ": " << *near.frame.rejected;
    EXPECT_TRUE(near.band_search) << truth.id;
    EXPECT_FALSE(whole.band_search) << truth.id;
    EXPECT_TRUE(near.segments.empty());
    std::set<int> near_lines, whole_lines;
    for (const LineObservation& line : near.frame.lines) {
      near_lines.insert(line.index);
      EXPECT_GE(line.points.size(), 30u) << truth.id << " line " << line.index;
    }
    for (const LineObservation& line : whole.frame.lines) whole_lines.insert(line.index);
    EXPECT_EQ(near_lines, whole_lines) << truth.id;
    ASSERT_TRUE(near.closed_form && near.vanishing_rays[0]);
    EXPECT_NEAR(near.closed_form->yaw, truth.truth->yaw, 0.05) << truth.id;
    EXPECT_NEAR(near.closed_form->pitch, truth.truth->pitch, 0.05) << truth.id;
    EXPECT_NEAR(near.closed_form->roll, truth.truth->roll, 0.05) << truth.id;
    EXPECT_NEAR(near.closed_form->height / truth.truth->height, 1.0, 0.003) << truth.id;
    previous = std::move(near);
  }
}

// The band search's edge points against the true image of their edge, as EdgePointsAreUnbiased
// measures the whole-image search's: it measures edges down to 3 px apart (the whole-image search
// 4 px), where the other edge's blur could pull the step's peak.
TEST_F(RenderedRoad, BandSearchEdgePointsAreUnbiased) {
  const Target target = ReadTargetFile(SourcePath("datasets/targets/render_road.json"));
  const Detector detector(rendered_->camera, target);
  const Dataset header = detector.DatasetHeader();
  FrameDetection previous = detector.Detect(Image(rendered_->frames[0]), "000000");
  double sum = 0.0, sum_squares = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 1; k < rendered_->frames.size(); ++k) {
    const Frame& truth = rendered_->frames[k];
    FrameDetection d = detector.DetectNear(Image(truth), truth.id, previous);
    ASSERT_TRUE(d.band_search) << truth.id;
    const GroundFromCamera pose = GroundFromCamera::FromPose(*truth.truth, header.camera_x);
    AddEdgeErrors(header, pose, d.frame, &sum, &sum_squares, &count);
    previous = std::move(d);
  }
  ASSERT_GT(count, 1000u);
  const double mean = sum / count, rms = std::sqrt(sum_squares / count);
  std::printf("band search edge points: %zu, mean signed error %.4f px, RMS %.4f px\n", count, mean,
              rms);
  EXPECT_LT(std::abs(mean), 0.05);
  EXPECT_LT(rms, 0.5);
}

// A previous frame whose pose is far off (here: 3 deg of pitch and 10 cm of lateral) leaves the
// band search nothing that agrees: the whole image is searched, and finds the frame's lines.
TEST_F(RenderedRoad, ABandSearchThatMissesFallsBackOnTheWholeImage) {
  const Target target = ReadTargetFile(SourcePath("datasets/targets/render_road.json"));
  const Detector detector(rendered_->camera, target);
  FrameDetection previous = detector.Detect(Image(rendered_->frames[0]), "000000");
  ASSERT_TRUE(previous.closed_form);
  previous.closed_form->pitch += 3.0;
  previous.closed_form->lateral += 0.1;
  const Frame& truth = rendered_->frames[1];
  const FrameDetection d = detector.DetectNear(Image(truth), truth.id, previous);
  ASSERT_FALSE(d.frame.rejected) << *d.frame.rejected;
  EXPECT_FALSE(d.band_search);
  ASSERT_TRUE(d.closed_form);
  EXPECT_NEAR(d.closed_form->pitch, truth.truth->pitch, 0.05);
}

// A bend after a straight road: the band search does not take the curved lines for straight
// ones (it falls back on the whole image, which refuses the frame).
TEST_F(RenderedRoad, ACurveAfterAStraightRoadIsRefusedInBandsToo) {
  const Target target = ReadTargetFile(SourcePath("datasets/targets/render_road.json"));
  const Detector detector(rendered_->camera, target);
  const FrameDetection previous = detector.Detect(Image(rendered_->frames[0]), "000000");
  ASSERT_FALSE(previous.frame.rejected);
  const fs::path folder = *folder_ / "curve";
  Scenario curve = ReadScenarioFile(SourcePath("datasets/scenarios/render_road_curve.json"));
  curve.drive.frames = 1;
  RenderScenario(curve, folder.string());
  const Dataset rendered = ReadDatasetFile((folder / "dataset.json").string());
  ASSERT_EQ(rendered.camera.width, rendered_->camera.width);
  const FrameDetection d = detector.DetectNear(
      cv::imread((folder / *rendered.frames[0].image).string(), cv::IMREAD_UNCHANGED), "curve",
      previous);
  EXPECT_TRUE(d.frame.rejected);
  EXPECT_FALSE(d.band_search);
}

// The target's roi: every point kept lies, under the frame's true pose, within the range ahead
// (to the few centimetres by which the closed form's pose differs), and points were left out.
TEST_F(RenderedRoad, PointsOutsideTheRoiAreLeftOut) {
  Target target = ReadTargetFile(SourcePath("datasets/targets/render_road.json"));
  target.roi = GroundRoi{8.0, 30.0};
  const Detector detector(rendered_->camera, target);
  Target wide = target;
  wide.roi.reset();
  const Detector everywhere(rendered_->camera, wide);
  const Frame& truth = rendered_->frames[0];
  const cv::Mat image = Image(truth);
  const FrameDetection d = detector.Detect(image, truth.id);
  const FrameDetection all = everywhere.Detect(image, truth.id);
  ASSERT_FALSE(d.frame.rejected) << *d.frame.rejected;
  ASSERT_FALSE(all.frame.rejected) << *all.frame.rejected;
  const GroundFromCamera pose = GroundFromCamera::FromPose(*truth.truth, target.camera_x);
  std::size_t kept = 0, found = 0;
  double nearest = 1e9, farthest = 0.0;
  for (const LineObservation& line : d.frame.lines) {
    for (const Eigen::Vector2d& p : UndistortPixels(rendered_->camera, line.points)) {
      const std::optional<Eigen::Vector3d> ground =
          BackProjectToGround(rendered_->camera.K(), pose, p);
      ASSERT_TRUE(ground);
      nearest = std::min(nearest, ground->x() - pose.translation.x());
      farthest = std::max(farthest, ground->x() - pose.translation.x());
      ++kept;
    }
  }
  for (const LineObservation& line : all.frame.lines) found += line.points.size();
  std::printf("roi 8 to 30 m: %zu of %zu points kept, from %.2f to %.2f m ahead\n", kept, found,
              nearest, farthest);
  EXPECT_GT(nearest, 7.9);
  EXPECT_LT(farthest, 30.5);
  EXPECT_LT(kept, found * 9 / 10);
  ASSERT_TRUE(d.closed_form);
  EXPECT_NEAR(d.closed_form->pitch, truth.truth->pitch, 0.05);
  EXPECT_NEAR(d.closed_form->height / truth.truth->height, 1.0, 0.005);
  // A roi beyond every point: refused, saying so.
  target.roi = GroundRoi{300.0, 400.0};
  const FrameDetection none = Detector(rendered_->camera, target).Detect(image, truth.id);
  ASSERT_TRUE(none.frame.rejected);
  EXPECT_EQ(*none.frame.rejected,
            "no line has points within the roi (the target's roi, 300.0 to 400.0 m ahead)");
}

// Without a mount guess the association has only the pattern to go by: every frame is either
// associated as with the guess or refused as ambiguous, never associated otherwise.
TEST_F(RenderedRoad, WithoutAGuessAFrameIsRightOrRefusedNeverWrong) {
  Target guessed = ReadTargetFile(SourcePath("datasets/targets/render_road.json"));
  Target bare = guessed;
  bare.mount_guess.reset();
  const Detector with_guess(rendered_->camera, guessed), without(rendered_->camera, bare);
  int right = 0;
  for (const Frame& truth : rendered_->frames) {
    const cv::Mat image = Image(truth);
    const FrameDetection a = with_guess.Detect(image, truth.id);
    const FrameDetection b = without.Detect(image, truth.id);
    if (b.frame.rejected) {
      EXPECT_NE(b.frame.rejected->find("more than one way"), std::string::npos)
          << *b.frame.rejected;
      continue;
    }
    ASSERT_EQ(a.frame.lines.size(), b.frame.lines.size()) << truth.id;
    for (std::size_t k = 0; k < a.frame.lines.size(); ++k)
      EXPECT_EQ(a.frame.lines[k].index, b.frame.lines[k].index) << truth.id;
    ++right;
  }
  std::printf("without a mount guess: %d of %zu frames associated\n", right,
              rendered_->frames.size());
  EXPECT_GT(right, 0);
}

// The floor grid (two directions, dark tape 25 mm, 640x480) and the sports track (five lines):
// every frame the detector uses (Detect, then SelectFrames) is near the truth (it refuses, with
// the reason, a frame whose lines do not agree on one pose), and it uses at least `min_used`.
void ExpectUsedFramesNearTheTruth(const std::string& name, const Scenario& scenario,
                                  const Target& target, std::size_t min_used, double max_deg = 0.05,
                                  std::size_t max_used = 1000, double max_height = 0.003) {
  const fs::path folder =
      fs::temp_directory_path() / ("groundcal_detect_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(folder);
  RenderScenario(scenario, folder.string());
  const Dataset rendered = ReadDatasetFile((folder / "dataset.json").string());
  const Detector detector(rendered.camera, target);
  // As `detect` does: each frame (in bands near the last frame used where it can), then the
  // selection over the sequence.
  SequenceDetector sequence(detector);
  std::vector<FrameDetection> detections;
  for (const Frame& truth : rendered.frames) {
    detections.push_back(sequence.Next(
        cv::imread((folder / *truth.image).string(), cv::IMREAD_UNCHANGED), truth.id));
  }
  SelectFrames(detections);
  std::size_t used = 0;
  for (std::size_t k = 0; k < rendered.frames.size(); ++k) {
    const Frame& truth = rendered.frames[k];
    const FrameDetection& d = detections[k];
    if (d.frame.rejected) {
      std::printf("%s %s refused: %s\n", name.c_str(), truth.id.c_str(), d.frame.rejected->c_str());
      continue;
    }
    ++used;
    ASSERT_TRUE(d.closed_form);
    EXPECT_NEAR(d.closed_form->yaw, truth.truth->yaw, max_deg) << name << " " << truth.id;
    EXPECT_NEAR(d.closed_form->pitch, truth.truth->pitch, max_deg) << name << " " << truth.id;
    EXPECT_NEAR(d.closed_form->roll, truth.truth->roll, max_deg) << name << " " << truth.id;
    EXPECT_NEAR(d.closed_form->height / truth.truth->height, 1.0, max_height)
        << name << " " << truth.id;
  }
  fs::remove_all(folder);
  EXPECT_GE(used, min_used) << name;
  EXPECT_LE(used, max_used) << name;
}

// A shipped scenario with its shipped target (datasets/scenarios/, datasets/targets/).
void ExpectUsedFramesNearTheTruth(const std::string& name, std::size_t min_used,
                                  double max_deg = 0.05, std::size_t max_used = 1000,
                                  double max_height = 0.003) {
  ExpectUsedFramesNearTheTruth(name,
                               ReadScenarioFile(SourcePath("datasets/scenarios/" + name + ".json")),
                               ReadTargetFile(SourcePath("datasets/targets/" + name + ".json")),
                               min_used, max_deg, max_used, max_height);
}

// Frame 000000 was refused by the selection when a set's vanishing point came from its lines
// alone (0.6 deg off, the pose right to 0.005 deg): the pose's vanishing point is used now.
TEST(Rendered, FloorGridFramesAreAllUsedAndNearTheTruth) {
  ExpectUsedFramesNearTheTruth("render_floor_grid", 4);
}

// Tile joints: the floor grid's tape 5 mm wide (2 px at most in the image), and a target that
// calls them thin lines (marking_width 0: a width the detector need not know). A joint the image
// resolves is a pair of opposite edges; each is measured as the ridge of the grey level. (They
// were refused: a thin line could match a single edge only.) The closed form of one frame is
// 0.37 % off in height (refined: 0.07 %; a joint has less contrast than tape).
TEST(Rendered, FloorJointsAsThinLinesAreAllUsedAndNearTheTruth) {
  Scenario scenario = ReadScenarioFile(SourcePath("datasets/scenarios/render_floor_grid.json"));
  ASSERT_TRUE(scenario.appearance);
  for (auto& [name, look] : scenario.appearance->markings) look.look.width = 0.005;
  Target target = ReadTargetFile(SourcePath("datasets/targets/render_floor_grid.json"));
  for (TargetLineSet& set : target.line_sets) set.marking_width = 0.0;
  ExpectUsedFramesNearTheTruth("render_floor_joints", scenario, target, 4, 0.05, 1000, 0.005);
}

TEST(Rendered, TrackFramesAreAllUsedAndNearTheTruth) {
  ExpectUsedFramesNearTheTruth("render_track", 4);
}

// A box over the left outer line: every frame is used, those where it hides the line with the
// three others, never associated with a shifted pattern (its long edges pass through the
// vanishing point like a marking's). In frame 000001 the base of the box was taken for the
// hidden line (closed form RMS 8.7 px): the frame is solved without the one target line whose
// removal lets the others agree. The closed form of one frame, whose lines the box cuts short,
// is 0.11 deg / 0.4 % off (the worst-frame limit after refine is 0.1 deg / 0.5 %).
TEST(Rendered, ObstacleFramesAreAllUsedAndNearTheTruth) {
  ExpectUsedFramesNearTheTruth("render_road_obstacle", 4, 0.15, 1000, 0.005);
}

// In frame 000001 of the obstacle scene the box's base is left out (above): its segments are no
// longer labelled as a line of the target (--debug-dir showed them as the hidden line's).
TEST(Rendered, ALeftOutLinesSegmentsAreNotAssociated) {
  const fs::path folder =
      fs::temp_directory_path() / ("groundcal_detect_left_out_" + std::to_string(::getpid()));
  fs::remove_all(folder);
  Scenario scenario = ReadScenarioFile(SourcePath("datasets/scenarios/render_road_obstacle.json"));
  scenario.drive.frames = 2;
  RenderScenario(scenario, folder.string());
  const Dataset rendered = ReadDatasetFile((folder / "dataset.json").string());
  const Detector detector(rendered.camera,
                          ReadTargetFile(SourcePath("datasets/targets/render_road_obstacle.json")));
  const FrameDetection d = detector.Detect(
      cv::imread((folder / *rendered.frames[1].image).string(), cv::IMREAD_UNCHANGED), "000001");
  fs::remove_all(folder);
  ASSERT_FALSE(d.frame.rejected) << *d.frame.rejected;
  const DetectionLineSet& set = detector.line_sets()[0];
  std::set<std::size_t> measured;  // target lines
  for (const LineObservation& o : d.frame.lines) measured.insert(set.lines[o.index].target_line);
  EXPECT_EQ(measured.size(), 3u);  // the hidden line's target line left out
  std::size_t associated = 0;
  for (const DetectedSegment& segment : d.segments) {
    if (segment.line < 0) continue;
    ++associated;
    EXPECT_TRUE(measured.count(set.lines[segment.line].target_line))
        << "a segment labelled line " << segment.line << ", whose target line is not measured";
  }
  EXPECT_GT(associated, 0u);
}

// A curb and the asphalt's border (`marking: edge`) beside painted lines.
TEST(Rendered, RoadEdgeFramesUsedAreNearTheTruth) {
  ExpectUsedFramesNearTheTruth("render_road_edge", 3, 0.1, 1000, 0.005);
}

// The road bends: no frame is used, and the reason says the lines bend.
TEST(Rendered, CurveFramesAreRefused) {
  ExpectUsedFramesNearTheTruth("render_road_curve", 0, 0.05, 0);
}

TEST(Rendered, ACurveIsRefusedForBending) {
  const fs::path folder =
      fs::temp_directory_path() / ("groundcal_detect_bend_" + std::to_string(::getpid()));
  fs::remove_all(folder);
  Scenario scenario = ReadScenarioFile(SourcePath("datasets/scenarios/render_road_curve.json"));
  scenario.drive.frames = 1;
  RenderScenario(scenario, folder.string());
  const Dataset rendered = ReadDatasetFile((folder / "dataset.json").string());
  const Detector detector(rendered.camera,
                          ReadTargetFile(SourcePath("datasets/targets/render_road_curve.json")));
  const FrameDetection d = detector.Detect(
      cv::imread((folder / *rendered.frames[0].image).string(), cv::IMREAD_UNCHANGED), "000000");
  fs::remove_all(folder);
  ASSERT_TRUE(d.frame.rejected);
  EXPECT_NE(d.frame.rejected->find("bend: a curve?"), std::string::npos) << *d.frame.rejected;
}

// KITTI's road frame test um_000000 (../shared/realdata/, with the camera-to-road plane from the
// LiDAR): the right curb, the dashed centre line and the left road edge. Either the frame is used
// and its closed form is near the plane (pitch and roll within 0.5 deg, height within 3 %), or it
// is refused with the reason; never a pose far from it. (Today it is refused: with three target
// lines any three features fit a map, and the mount guess's word — where it puts the camera
// across the lines — picks rails beyond the curb for the centre line and the left edge, whose
// closed form fits the three lines to 2.3 px only.)
TEST(RealRoad, KittiFrameIsNearTheLidarPlaneOrRefused) {
  const std::string dir = SourcePath("../shared/realdata/kitti-road-um/");
  if (!fs::exists(dir + "images/test_um_000000.png")) {
    GTEST_SKIP() << "the real road frames are not here (" << dir << ")";
  }
  CameraIntrinsics camera;
  camera.width = 1242;
  camera.height = 375;
  camera.fx = camera.fy = 721.5377;
  camera.cx = 609.5593;
  camera.cy = 172.854;
  Target target;
  TargetLineSet set;
  set.set.name = "road";
  set.set.offsets = {-3.016, 0.0, 3.49};
  set.marking_width = 0.12;
  set.lines.resize(3);
  set.lines[0].marking = Marking::kEdge;
  set.lines[1].dashed = true;
  set.lines[2].marking = Marking::kEdge;
  target.line_sets.push_back(set);
  target.mount_guess = GroundPose{0.0, 0.0, 0.0, 1.65, -1.2, std::nullopt};
  const Detector detector(camera, target);
  const FrameDetection d = detector.Detect(
      cv::imread(dir + "images/test_um_000000.png", cv::IMREAD_UNCHANGED), "test_um_000000");
  if (d.frame.rejected) {
    std::printf("KITTI test um_000000 refused: %s\n", d.frame.rejected->c_str());
    EXPECT_FALSE(d.frame.rejected->empty());
    return;
  }
  ASSERT_TRUE(d.closed_form);
  // The plane's pose (PROVENANCE.md): pitch 0.512, roll 1.234 deg, height 1.5631 m.
  EXPECT_NEAR(d.closed_form->pitch, 0.512, 0.5);
  EXPECT_NEAR(d.closed_form->roll, 1.234, 0.5);
  EXPECT_NEAR(d.closed_form->height / 1.5631, 1.0, 0.03);
}

// opencv-doc's chessboard photographs (a board held in front of the camera: "the ground" is the
// board's plane), from the JPEG files: the rows and the columns, refined per frame, against
// cv::solvePnP on the same 54 corners.
TEST(ChessboardMode, OpenCvSamplesAgreeWithSolvePnP) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/data/";
  if (!fs::exists(dir + "left01.jpg") || !fs::exists(dir + "left_intrinsics.yml")) {
    GTEST_SKIP() << "opencv-doc's sample images are not installed (" << dir << ")";
  }
  const CameraIntrinsics camera = ReadCameraFile(dir + "left_intrinsics.yml");
  Target target;
  target.chessboard = TargetChessboard{9, 6, 0.025};
  const Detector detector(camera, target);
  Dataset dataset = detector.DatasetHeader();
  std::vector<GroundFromCamera> pnp;
  for (const char* name : {"left01", "left02", "left03", "left04", "left05", "left06", "left07",
                           "left08", "left09", "left11", "left12", "left13", "left14"}) {
    const cv::Mat image = cv::imread(dir + name + ".jpg", cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty()) << name;
    FrameDetection d = detector.Detect(image, name);
    if (d.frame.rejected) {
      ADD_FAILURE() << name << ": " << *d.frame.rejected;
      continue;
    }
    ASSERT_EQ(d.frame.lines.size(), 15u);
    // The corners back from the rows: row r, corner c at board (c, r) * square.
    std::vector<cv::Point3d> board;
    std::vector<cv::Point2d> pixels;
    for (const LineObservation& line : d.frame.lines) {
      if (line.set != "rows") continue;
      for (std::size_t c = 0; c < line.points.size(); ++c) {
        board.emplace_back(c * 0.025, line.index * 0.025, 0.0);
        pixels.emplace_back(line.points[c].x(), line.points[c].y());
      }
    }
    cv::Mat K(3, 3, CV_64F), rvec, tvec;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K.at<double>(r, c) = camera.K()(r, c);
    ASSERT_TRUE(cv::solvePnP(board, pixels, K, camera.distortion, rvec, tvec, false,
                             cv::SOLVEPNP_ITERATIVE));
    OpenCvExtrinsics extrinsics;
    extrinsics.rvec = Eigen::Vector3d(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
    extrinsics.tvec = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    pnp.push_back(FromBoardOnGround(extrinsics, Eigen::Vector2d::Zero()));
    dataset.frames.push_back(d.frame);
  }
  ASSERT_GE(dataset.frames.size(), 10u);
  const Result refined = Refine(dataset);
  std::vector<double> rotation, height;
  for (std::size_t k = 0; k < dataset.frames.size(); ++k) {
    ASSERT_TRUE(refined.frames[k].ok) << refined.frames[k].id << ": " << refined.frames[k].error;
    const GroundFromCamera ours =
        GroundFromCamera::FromPose(refined.frames[k].pose, dataset.camera_x);
    rotation.push_back(RotationDifferenceDeg(ours.rotation, pnp[k].rotation));
    height.push_back(std::abs(ours.translation.z() / pnp[k].translation.z() - 1.0));
  }
  std::sort(rotation.begin(), rotation.end());
  std::sort(height.begin(), height.end());
  const double median_rotation = rotation[rotation.size() / 2];
  const double median_height = height[height.size() / 2];
  std::printf(
      "chessboard mode, %zu photographs: rotation vs solvePnP median %.4f deg (max %.4f), "
      "height median %.4f %% (max %.4f %%)\n",
      rotation.size(), median_rotation, rotation.back(), 100 * median_height, 100 * height.back());
  EXPECT_LE(median_rotation, 0.05);
  EXPECT_LE(median_height, 0.0005);
}

// The board's symmetry: its origin may be taken at the opposite corner (yaw 180 deg away, X and
// lateral the board's size). The corner nearest a prior's yaw (the previous frames', the mount
// guess) is taken, so that a sequence's poses are of one corner.
TEST(ChessboardMode, TheOriginIsTheCornerNearestThePriorsYaw) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/data/";
  if (!fs::exists(dir + "left01.jpg") || !fs::exists(dir + "left_intrinsics.yml")) {
    GTEST_SKIP() << "opencv-doc's sample images are not installed (" << dir << ")";
  }
  const CameraIntrinsics camera = ReadCameraFile(dir + "left_intrinsics.yml");
  Target target;
  target.chessboard = TargetChessboard{9, 6, 0.025};
  const Detector detector(camera, target);
  std::vector<cv::Mat> images;
  std::vector<double> image_rule;
  for (const char* name : {"left01", "left02", "left03", "left04"}) {
    images.push_back(cv::imread(dir + name + ".jpg", cv::IMREAD_UNCHANGED));
    const FrameDetection d = detector.Detect(images.back(), name);
    ASSERT_FALSE(d.frame.rejected) << name;
    ASSERT_TRUE(d.closed_form);
    image_rule.push_back(d.closed_form->yaw);
    // A prior half a turn away: the same corners, labelled from the opposite corner.
    GroundPose prior = *d.closed_form;
    prior.yaw = WrappedDeg(prior.yaw + 170.0);
    const FrameDetection turned = detector.Detect(images.back(), name, prior);
    ASSERT_TRUE(turned.closed_form) << name;
    EXPECT_NEAR(std::abs(WrappedDeg(turned.closed_form->yaw - d.closed_form->yaw)), 180.0, 1e-4)
        << name;
    EXPECT_NEAR(turned.closed_form->pitch, d.closed_form->pitch, 1e-4) << name;
    EXPECT_NEAR(turned.closed_form->height, d.closed_form->height, 1e-6) << name;
    ASSERT_EQ(turned.frame.lines.size(), d.frame.lines.size());
    EXPECT_EQ(turned.frame.lines[0].points.front(), d.frame.lines[5].points.back()) << name;
    // A prior near the image's rule keeps it.
    prior.yaw = WrappedDeg(d.closed_form->yaw + 30.0);
    EXPECT_EQ(detector.Detect(images.back(), name, prior).frame.lines[0].points,
              d.frame.lines[0].points)
        << name;
  }
  // A mount guess half a turn from the first frame's rule: every frame of the sequence at the
  // guess's corner.
  target.mount_guess =
      GroundPose{WrappedDeg(image_rule[0] + 180.0), -30.0, 0.0, 0.4, 0.0, std::nullopt};
  const Detector guessed(camera, target);
  SequenceDetector sequence(guessed);
  for (std::size_t k = 0; k < images.size(); ++k) {
    const FrameDetection d = sequence.Next(images[k], "f" + std::to_string(k));
    if (d.frame.rejected) continue;  // the guess's pitch and height are rough
    ASSERT_TRUE(d.closed_form);
    EXPECT_LT(std::abs(WrappedDeg(d.closed_form->yaw - target.mount_guess->yaw)), 90.0) << k;
  }
  // Without a guess: the first frame's rule, then the frames before's circular mean.
  SequenceDetector plain(detector);
  std::vector<double> yaws;
  for (std::size_t k = 0; k < images.size(); ++k) {
    const FrameDetection d = plain.Next(images[k], "f" + std::to_string(k));
    ASSERT_TRUE(d.closed_form) << k;
    yaws.push_back(d.closed_form->yaw);
  }
  EXPECT_NEAR(yaws[0], image_rule[0], 1e-9);
  for (const double yaw : yaws) EXPECT_LT(std::abs(WrappedDeg(yaw - CircularMeanDeg(yaws))), 90.0);
}

}  // namespace
}  // namespace groundcal
