// The bird's-eye view and the overlay (views.h). On the rendered road, the markings measured in
// the bird's-eye view through the truth pose, and through the pose detect's closed form found,
// lie within 2 pixels (4 cm) of the target's lines from 6 to 40 m; with the pitch 0.5 deg off
// they do not (the far markings fan out by decimetres). The overlay draws on the photo, in
// colour, and says why a refused frame was refused.
#include "groundcal/views.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/dataset.h"
#include "groundcal/detect.h"
#include "groundcal/error.h"
#include "groundcal/render.h"
#include "groundcal/simulator.h"
#include "groundcal/target.h"
#include "test_util.h"

namespace groundcal {
namespace {

namespace fs = std::filesystem;
using testing::SourcePath;

struct RenderedRoad {
  Dataset truth;
  cv::Mat photo;
  Target target;
};

const RenderedRoad& Road() {
  static const RenderedRoad road = [] {
    const fs::path folder =
        fs::temp_directory_path() / ("groundcal_views_" + std::to_string(::getpid()));
    fs::remove_all(folder);
    Scenario scenario = ReadScenarioFile(SourcePath("datasets/scenarios/render_road.json"));
    scenario.drive.frames = 1;
    RenderScenario(scenario, folder.string());
    RenderedRoad r;
    r.truth = ReadDatasetFile((folder / "dataset.json").string());
    r.photo = cv::imread((folder / *r.truth.frames[0].image).string(), cv::IMREAD_UNCHANGED);
    r.target = ReadTargetFile(SourcePath("datasets/targets/render_road.json"));
    fs::remove_all(folder);
    return r;
  }();
  return road;
}

// The largest distance (pixels) between a marking's paint, measured in the bird's-eye view row
// by row from `near` to `far` m ahead (the brightness-weighted centroid of the pixels 30 grey
// levels above the row's median, within 15 px of the line), and its target line; rows across a
// dash's gap or end are skipped. `rows_measured` counts the rows with paint.
double WorstMarkingOffsetPx(const GroundPose& pose, double near, double far, int* rows_measured,
                            double* farthest = nullptr) {
  const RenderedRoad& road = Road();
  ViewOptions o;
  o.draw_target = false;
  const cv::Mat view =
      BirdsEyeView(road.photo, road.truth.camera, pose, road.truth.camera_x, {}, o);
  cv::Mat grey;
  cv::extractChannel(view, grey, 0);
  const double x0 = pose.x.value_or(road.truth.camera_x);
  double worst = 0.0;
  *rows_measured = 0;
  for (double d = near; d <= far; d += 0.5) {
    for (const double offset : road.target.line_sets[0].set.offsets) {
      const Eigen::Vector2d expected = BirdsEyePixel({x0 + d, offset}, x0, o);
      const int row = static_cast<int>(std::lround(expected.y()));
      const int c0 = static_cast<int>(std::lround(expected.x()));
      if (row < 0 || row >= grey.rows) continue;  // 40 m is the view's top edge
      std::vector<int> values;
      for (int c = 0; c < grey.cols; ++c) values.push_back(grey.at<unsigned char>(row, c));
      std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
      const double floor = values[values.size() / 2] + 30.0;
      double sum = 0.0, weighted = 0.0;
      for (int c = std::max(0, c0 - 15); c <= std::min(grey.cols - 1, c0 + 15); ++c) {
        const double w = grey.at<unsigned char>(row, c) - floor;
        if (w <= 0.0) continue;
        sum += w;
        weighted += w * c;
      }
      // A gap between dashes, or a dash's end: far away one image row covers a metre of the road,
      // and where it covers part of a dash (whose image is slanted) the paint's centroid moves
      // sideways, by up to 2.7 px at 37 m. A row across a whole marking sums 400 to 650.
      if (sum < 300.0) continue;
      ++*rows_measured;
      if (farthest) *farthest = std::max(*farthest, d);
      worst = std::max(worst, std::abs(weighted / sum - expected.x()));
    }
  }
  return worst;
}

TEST(BirdsEyeView, MarkingsLieOnTheTargetsLinesThroughTheTruthPose) {
  int rows = 0;
  double farthest = 0.0;
  const double worst =
      WorstMarkingOffsetPx(*Road().truth.frames[0].truth, 6.0, 40.0, &rows, &farthest);
  std::printf("truth pose: worst %.2f px over %d marking rows, to %.1f m\n", worst, rows, farthest);
  EXPECT_GT(rows, 100);
  EXPECT_GE(farthest, 38.0);
  EXPECT_LE(worst, 2.0);
}

TEST(BirdsEyeView, AndThroughTheDetectedPoseButNotWithThePitchHalfADegreeOff) {
  const RenderedRoad& road = Road();
  const Detector detector(road.truth.camera, road.target);
  const FrameDetection d = detector.Detect(road.photo, "000000");
  ASSERT_FALSE(d.frame.rejected) << *d.frame.rejected;
  ASSERT_TRUE(d.closed_form);
  int rows = 0;
  const double worst = WorstMarkingOffsetPx(*d.closed_form, 6.0, 40.0, &rows);
  std::printf("detected pose: worst %.2f px over %d marking rows\n", worst, rows);
  EXPECT_GT(rows, 100);
  EXPECT_LE(worst, 2.0);
  GroundPose wrong = *d.closed_form;
  wrong.pitch += 0.5;
  const double off = WorstMarkingOffsetPx(wrong, 6.0, 40.0, &rows);
  std::printf("pitch 0.5 deg off: worst %.2f px over %d marking rows\n", off, rows);
  EXPECT_GT(off, 2.0);
}

TEST(BirdsEyeView, TheViewsSizeIsItsRangeOverItsResolution) {
  ViewOptions o;
  o.near = 0.0;
  o.far = 10.0;
  o.half_width = 2.0;
  o.metres_per_pixel = 0.05;
  const cv::Mat view = BirdsEyeView(Road().photo, Road().truth.camera,
                                    *Road().truth.frames[0].truth, Road().truth.camera_x, {}, o);
  EXPECT_EQ(view.rows, 200);
  EXPECT_EQ(view.cols, 80);
  o.metres_per_pixel = 0.0;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(Overlay, DrawsInColourOnThePhotoAndSaysWhyAFrameWasRefused) {
  const RenderedRoad& road = Road();
  Dataset dataset = road.truth;
  Frame frame = dataset.frames[0];
  FrameResult result;
  result.id = frame.id;
  result.ok = true;
  result.pose = *frame.truth;
  result.rms_px = 0.2;
  const cv::Mat drawn = DrawOverlay(road.photo, dataset, frame, &result);
  ASSERT_EQ(drawn.type(), CV_8UC3);
  EXPECT_EQ(drawn.size(), road.photo.size());
  // The horizon (yellow) crosses the image.
  int yellow = 0;
  for (int r = 0; r < drawn.rows; ++r) {
    const cv::Vec3b p = drawn.at<cv::Vec3b>(r, drawn.cols / 2);
    yellow += p[0] < 60 && p[1] > 200 && p[2] > 200;
  }
  EXPECT_GT(yellow, 0);
  frame.rejected = "set lanes: fewer than 3 of its lines found";
  const cv::Mat refused = DrawOverlay(road.photo, dataset, frame, nullptr);
  int red = 0;
  for (int r = 0; r < refused.rows / 4; ++r) {
    for (int c = 0; c < refused.cols / 2; ++c) {
      const cv::Vec3b p = refused.at<cv::Vec3b>(r, c);
      red += p[2] > 200 && p[1] < 60 && p[0] < 60;
    }
  }
  EXPECT_GT(red, 100);  // the reason's words
}

// Orange, the bird's-eye view's target dashes.
int DashPixels(const cv::Mat& view) {
  int n = 0;
  for (int r = 0; r < view.rows; ++r) {
    for (int c = 0; c < view.cols; ++c) {
      const cv::Vec3b p = view.at<cv::Vec3b>(r, c);
      n += p[0] < 60 && p[1] > 120 && p[2] > 200;
    }
  }
  return n;
}

// The photo's grey (not black) in the view's middle half, away from the ticks and their labels.
int PhotoPixels(const cv::Mat& view) {
  int n = 0;
  for (int r = 0; r < view.rows; ++r) {
    for (int c = view.cols / 4; c < 3 * view.cols / 4; ++c) {
      const cv::Vec3b p = view.at<cv::Vec3b>(r, c);
      n += p[0] > 0 && p[0] == p[1] && p[1] == p[2];
    }
  }
  return n;
}

// Issue 27: a result with one frame at X = 1e16 looped for ever in both pictures (x += step did
// not move x), and one 1e300 m to the side filled memory with the overlay's ground points. Every
// pose here draws a picture of the photo's size (a hang or an out-of-memory fails the test by
// CTest's timeout or std::bad_alloc). The bird's-eye view (the ground around the lines' Y = 0)
// shows the photo and the lane lines' dashes where the camera is on the road (the truth, and
// 900 km or 10 000 km along it), and the dashes without the photo where the camera is 900 km or
// more aside (it sees none of that ground).
TEST(Views, APoseFarFromTheLinesOrAtAnyNumberDrawsInBoundedWork) {
  const RenderedRoad& road = Road();
  const GroundPose truth = *road.truth.frames[0].truth;
  enum class Seen { kAnything, kTheRoad, kNoGround };
  std::vector<std::pair<GroundPose, Seen>> poses;
  for (const double v : {9e5, -9e5, 1e7, 1e16, -1e16, 1e300, -1e300, 1.7e308}) {
    GroundPose p = truth;
    p.x = v;
    poses.push_back({p, std::abs(v) <= 1e7 ? Seen::kTheRoad : Seen::kAnything});
    p = truth;
    p.lateral = v;
    poses.push_back({p, Seen::kNoGround});
    p = truth;
    p.height = std::abs(v);
    poses.push_back({p, Seen::kAnything});
    p = truth;
    p.yaw = v;
    p.roll = -v;
    poses.push_back({p, Seen::kAnything});
  }
  ViewOptions small;  // a quarter of the default view's pixels, same range
  small.metres_per_pixel = 0.04;
  const cv::Mat truth_view = BirdsEyeView(road.photo, road.truth.camera, truth, road.truth.camera_x,
                                          road.truth.line_sets, small);
  EXPECT_GT(DashPixels(truth_view), 100);
  EXPECT_GT(PhotoPixels(truth_view), 10000);
  for (const auto& [pose, seen] : poses) {
    SCOPED_TRACE("x " + std::to_string(pose.x.value_or(road.truth.camera_x)) + " lateral " +
                 std::to_string(pose.lateral) + " height " + std::to_string(pose.height) + " yaw " +
                 std::to_string(pose.yaw));
    FrameResult result;
    result.id = road.truth.frames[0].id;
    result.ok = true;
    result.pose = pose;
    const cv::Mat overlay =
        DrawOverlay(road.photo, road.truth, road.truth.frames[0], &result, small);
    EXPECT_EQ(overlay.size(), road.photo.size());
    const cv::Mat view = BirdsEyeView(road.photo, road.truth.camera, pose, road.truth.camera_x,
                                      road.truth.line_sets, small);
    EXPECT_EQ(view.rows, 950);
    EXPECT_EQ(view.cols, 400);
    // The lanes run along X: 900 km and 10 000 km down the road they are in view as here.
    if (seen == Seen::kTheRoad) {
      EXPECT_GT(PhotoPixels(view), 10000);
      EXPECT_GT(DashPixels(view), 100);
    } else if (seen == Seen::kNoGround) {
      EXPECT_EQ(PhotoPixels(view), 0);
      EXPECT_GT(DashPixels(view), 100);
    }
  }
}

}  // namespace
}  // namespace groundcal
