// groundcal render (render.h): the rendered markings' edges, the surfaces' edges and the curved
// lines lie where the camera model puts their true image; the sky is above the true horizon;
// obstacles hide what lies behind them; the same scenario gives the same bytes; and the
// dataset's frames carry `image` with no lines. The `appearance` keys: render_keys_test.cc.
#include "groundcal/render.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/projection.h"
#include "groundcal/simulator.h"
#include "test_util.h"

namespace groundcal {
namespace {

namespace fs = std::filesystem;

// A road camera with distortion, two solid lines, no texture, no blur, no noise.
Scenario EdgeScenario(int supersampling, double scale = 1.0) {
  Scenario s;
  s.camera.width = static_cast<int>(640 * scale);
  s.camera.height = static_cast<int>(480 * scale);
  s.camera.fx = 500.0 * scale;
  s.camera.fy = 505.0 * scale;
  s.camera.cx = 322.0 * scale;
  s.camera.cy = 236.5 * scale;
  s.camera.distortion = {-0.15, 0.04, 0.001, -0.0005};
  s.mount.pitch = -8.0;
  s.mount.height = 1.2;
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = {-1.75, 0.0, 1.75};
  s.line_sets = {lanes};
  Appearance a;
  a.supersampling = supersampling;
  a.texture_amplitude = 0.0;
  a.ground_grey = 100.0;
  a.bright_grey = 220.0;
  a.sky_grey = 180.0;
  LineSetLook look;
  look.look.width = 0.15;
  a.markings["lanes"] = look;
  s.appearance = a;
  s.drive.frames = 1;
  return s;
}

GroundFromCamera EdgePose() {
  GroundPose pose;
  pose.yaw = 2.0;
  pose.pitch = -8.0;
  pose.roll = 1.5;
  pose.height = 1.2;
  pose.lateral = 0.3;
  return GroundFromCamera::FromPose(pose);
}

// The raw column where the ground line Y = y crosses the image row j (bisection along X), or
// NaN when it does not within [0.5, 200] m ahead. `distorted` false: the pinhole image alone.
double TrueEdgeColumn(const CameraIntrinsics& camera, const GroundFromCamera& pose, double y,
                      double j, bool distorted = true) {
  const auto raw = [&](double x) {
    const Eigen::Vector2d ideal = *ProjectGroundPoint(camera.K(), pose, Eigen::Vector2d(x, y));
    return distorted ? DistortPixel(camera, ideal) : ideal;
  };
  double near = 0.5, far = 200.0;
  if (!(raw(near).y() > j && raw(far).y() < j)) return std::nan("");
  for (int k = 0; k < 80; ++k) {
    const double mid = 0.5 * (near + far);
    (raw(mid).y() > j ? near : far) = mid;
  }
  return raw(0.5 * (near + far)).x();
}

// The edge of a marking along row j by the area under the profile, exact for pixels that
// average their area: from a pixel of pure ground `from` to a pixel of pure marking `to` (either
// order), the edge lies the covered fraction's sum away from the marking pixel's far side.
double MeasuredEdge(const GreyImage<float>& image, int j, int from, int to, double ground,
                    double marking) {
  const int step = to > from ? 1 : -1;
  double covered = 0.0;
  for (int i = from; i != to + step; i += step) {
    covered += (image.at(i, j) - ground) / (marking - ground);
  }
  return step > 0 ? (to + 0.5) - covered : (to - 0.5) + covered;
}

// 16 x 16 rays per pixel on a 320 x 240 image: the worst edge is 0.017 px off (with 3 x 3 the
// per-row error is 0.09 px RMS, up to 0.23 px, and its mean over the rows -0.001 px).
TEST(RenderTest, MarkingEdgesLieOnTheTrueEdgesImage) {
  const Scenario scenario = EdgeScenario(16, 0.5);
  const GroundRenderer renderer(scenario);
  const GroundFromCamera pose = EdgePose();
  const GreyImage<float> image = renderer.Shade(pose, 0.0);
  const CameraIntrinsics& camera = scenario.camera;
  const double half = 0.075;
  double worst = 0.0, worst_pinhole = 0.0;
  int edges = 0;
  for (int j = 0; j < camera.height; ++j) {
    for (const double offset : scenario.line_sets[0].offsets) {
      const double left = TrueEdgeColumn(camera, pose, offset + half, j);  // Y left = smaller i
      const double right = TrueEdgeColumn(camera, pose, offset - half, j);
      if (!(std::isfinite(left) && std::isfinite(right))) continue;
      if (right - left < 4.0 || left < 6.0 || right > camera.width - 7.0) continue;
      const int centre = static_cast<int>(std::lround(0.5 * (left + right)));
      const double l =
          MeasuredEdge(image, j, static_cast<int>(std::floor(left)) - 3, centre, 100.0, 220.0);
      const double r =
          MeasuredEdge(image, j, static_cast<int>(std::ceil(right)) + 3, centre, 100.0, 220.0);
      worst = std::max({worst, std::abs(l - left), std::abs(r - right)});
      const double pinhole = TrueEdgeColumn(camera, pose, offset + half, j, false);
      if (std::isfinite(pinhole)) worst_pinhole = std::max(worst_pinhole, std::abs(l - pinhole));
      edges += 2;
    }
  }
  EXPECT_GT(edges, 200);
  EXPECT_LT(worst, 0.05) << "the rendered edges are off their true image";
  // The test can tell: the pinhole image of the same edges (distortion ignored) is far off.
  EXPECT_GT(worst_pinhole, 1.0);
}

// Edges (a curb, the asphalt's border): the lines at -1.75 and 1.75 are edges, the surface beyond
// each (away from offset 0: Y < -1.75 right of the camera, Y > 1.75 left of it) another grey.
// Each boundary lies where the camera model puts the ground line, within 0.05 px, as the
// markings' edges do (16 x 16 rays, 320 x 240).
TEST(RenderTest, SurfaceEdgesLieOnTheTrueEdgesImage) {
  Scenario scenario = EdgeScenario(16, 0.5);
  LineSetLook& look = scenario.appearance->markings["lanes"];
  MarkingLook right = look.look, left = look.look;
  right.paint = left.paint = MarkingPaint::kEdge;
  right.far_grey = 170.0;  // Y < -1.75
  left.far_grey = 40.0;    // Y > 1.75
  look.lines = {right, look.look, left};
  const GroundRenderer renderer(scenario);
  const GroundFromCamera pose = EdgePose();
  const GreyImage<float> image = renderer.Shade(pose, 0.0);
  const CameraIntrinsics& camera = scenario.camera;
  double worst = 0.0, sum = 0.0;
  int edges = 0, beyond_right = 0, beyond_left = 0;
  for (int j = 0; j < camera.height; ++j) {
    // Rows where the marking at 0 is clear of the edges' windows (near the horizon it is not).
    const double centre = TrueEdgeColumn(camera, pose, 0.0, j);
    const auto clear = [&](double column) {
      return std::isfinite(column) && column > 8.0 && column < camera.width - 9.0 &&
             !(std::abs(column - centre) < 10.0);
    };
    // The right edge (offset -1.75): ground left of it (smaller i), 170 right of it.
    const double r = TrueEdgeColumn(camera, pose, -1.75, j);
    if (clear(r)) {
      const int from = static_cast<int>(std::floor(r)) - 3, to = static_cast<int>(std::ceil(r)) + 3;
      const double e = MeasuredEdge(image, j, from, to, 100.0, 170.0);
      worst = std::max(worst, std::abs(e - r));
      sum += e - r;
      ++edges;
      EXPECT_EQ(image.at(to + 2, j), 170.0f) << "beyond the right edge, row " << j;
      EXPECT_EQ(image.at(from - 2, j), 100.0f) << "before the right edge, row " << j;
      ++beyond_right;
    }
    // The left edge (offset 1.75): 40 left of it, ground right of it.
    const double l = TrueEdgeColumn(camera, pose, 1.75, j);
    if (clear(l)) {
      const int from = static_cast<int>(std::ceil(l)) + 3, to = static_cast<int>(std::floor(l)) - 3;
      const double e = MeasuredEdge(image, j, from, to, 100.0, 40.0);
      worst = std::max(worst, std::abs(e - l));
      sum += e - l;
      ++edges;
      EXPECT_EQ(image.at(to - 2, j), 40.0f) << "beyond the left edge, row " << j;
      ++beyond_left;
    }
  }
  EXPECT_GT(beyond_right, 50);
  EXPECT_GT(beyond_left, 50);
  EXPECT_LT(worst, 0.05) << "the rendered boundaries are off their true image";
  EXPECT_LT(std::abs(sum / edges), 0.01);
  std::printf("surface edges: %d, worst %.4f px, mean signed %.5f px\n", edges, worst, sum / edges);
}

// The road bending from X = 3 m on (radius 25 m, towards +Y): the markings' edges lie on the
// image of their arcs (the line at y the circle of radius 25 - y about (3, 25)), within 0.05 px,
// and far from the image of their straight continuation. Markings 0.3 m wide, to be 4 px wide
// far enough along the arcs.
TEST(RenderTest, CurvedLinesLieOnTheirArcsImage) {
  Scenario scenario = EdgeScenario(16, 0.5);
  scenario.appearance->markings["lanes"].look.width = 0.3;
  const double start = 3.0, radius = 25.0;
  CurveLook curve;
  curve.start = start;
  curve.curvature = 1.0 / radius;
  scenario.appearance->curve = curve;
  const GroundRenderer renderer(scenario);
  const GroundFromCamera pose = EdgePose();
  const GreyImage<float> image = renderer.Shade(pose, 0.0);
  const CameraIntrinsics& camera = scenario.camera;
  // The raw column where the arc of the line at y crosses row j (bisection along X up to 20 m,
  // where every arc still goes forward), or NaN.
  const auto arc_column = [&](double y, double j) {
    const auto raw = [&](double x) {
      Eigen::Vector2d ground(x, y);
      if (x > start) {
        const double rho = radius - y, dx = x - start;
        ground.y() = radius - std::sqrt(rho * rho - dx * dx);
      }
      return DistortPixel(camera, *ProjectGroundPoint(camera.K(), pose, ground));
    };
    double near = 0.5, far = 20.0;
    if (!(raw(near).y() > j && raw(far).y() < j)) return std::nan("");
    for (int k = 0; k < 80; ++k) {
      const double mid = 0.5 * (near + far);
      (raw(mid).y() > j ? near : far) = mid;
    }
    return raw(0.5 * (near + far)).x();
  };
  const double half = 0.15;
  double worst = 0.0, worst_straight = 0.0;
  int edges = 0;
  for (int j = 0; j < camera.height; ++j) {
    for (const double offset : scenario.line_sets[0].offsets) {
      const double left = arc_column(offset + half, j);
      const double right = arc_column(offset - half, j);
      if (!(std::isfinite(left) && std::isfinite(right))) continue;
      if (right - left < 4.0 || left < 6.0 || right > camera.width - 7.0) continue;
      // Where the arcs turn across the image, an edge crosses a row over more pixels than the
      // measurement's window (3 px beyond the edge): those rows are left out.
      const double slope = std::max(
          std::abs(arc_column(offset + half, j + 0.5) - arc_column(offset + half, j - 0.5)),
          std::abs(arc_column(offset - half, j + 0.5) - arc_column(offset - half, j - 0.5)));
      if (!(slope < 2.0)) continue;
      const int centre = static_cast<int>(std::lround(0.5 * (left + right)));
      const double l =
          MeasuredEdge(image, j, static_cast<int>(std::floor(left)) - 3, centre, 100.0, 220.0);
      const double r =
          MeasuredEdge(image, j, static_cast<int>(std::ceil(right)) + 3, centre, 100.0, 220.0);
      worst = std::max({worst, std::abs(l - left), std::abs(r - right)});
      const double straight = TrueEdgeColumn(camera, pose, offset + half, j);
      if (std::isfinite(straight))
        worst_straight = std::max(worst_straight, std::abs(l - straight));
      edges += 2;
    }
  }
  std::printf("curved edges: %d, worst %.4f px, off the straight lines by up to %.1f px\n", edges,
              worst, worst_straight);
  EXPECT_GT(edges, 100);
  EXPECT_LT(worst, 0.05) << "the rendered edges are off their arcs' image";
  EXPECT_GT(worst_straight, 5.0) << "the lines do not bend";
}

TEST(RenderTest, SkyAboveTheHorizonGroundBelow) {
  const Scenario scenario = EdgeScenario(2);
  const GroundRenderer renderer(scenario);
  const GroundFromCamera pose = EdgePose();
  const GreyImage<float> image = renderer.Shade(pose, 0.0);
  const CameraIntrinsics& camera = scenario.camera;
  int checked = 0;
  // The horizon: the images of horizontal directions.
  for (double phi = -40.0; phi <= 40.0; phi += 0.5) {
    const Eigen::Vector3d d(std::cos(phi * kDegToRad), std::sin(phi * kDegToRad), 0.0);
    const Eigen::Vector3d c = pose.rotation.transpose() * d;
    const Eigen::Vector3d h = camera.K() * (c / c.z());
    const Eigen::Vector2d raw = DistortPixel(camera, h.head<2>());
    const int i = static_cast<int>(std::lround(raw.x()));
    if (i < 0 || i >= camera.width || raw.y() < 3.0 || raw.y() > camera.height - 4.0) continue;
    for (int j = 0; j < camera.height; ++j) {
      if (j < raw.y() - 2.0) {
        ASSERT_EQ(image.at(i, j), 180.0f) << "pixel (" << i << ", " << j << ")";
      } else if (j > raw.y() + 2.0) {
        ASSERT_NE(image.at(i, j), 180.0f) << "pixel (" << i << ", " << j << ")";
      }
    }
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

// ---- obstacles ---------------------------------------------------------------------------------

// The distance along c + lambda d (lambda > 0) to the nearest face of the box that the ray
// crosses, face by face (the five planes, each point tested against its rectangle), or +inf.
double NearestFace(const Eigen::Vector3d& c, const Eigen::Vector3d& d, const BoxLook& b) {
  double nearest = std::numeric_limits<double>::infinity();
  const auto face = [&](int axis, double plane, int a1, double lo1, double hi1, int a2, double lo2,
                        double hi2) {
    if (d[axis] == 0.0) return;
    const double lambda = (plane - c[axis]) / d[axis];
    if (!(lambda > 0.0)) return;
    const Eigen::Vector3d p = c + lambda * d;
    if (p[a1] >= lo1 && p[a1] <= hi1 && p[a2] >= lo2 && p[a2] <= hi2) {
      nearest = std::min(nearest, lambda);
    }
  };
  face(0, b.x0, 1, b.y0, b.y1, 2, 0.0, b.height);
  face(0, b.x1, 1, b.y0, b.y1, 2, 0.0, b.height);
  face(1, b.y0, 0, b.x0, b.x1, 2, 0.0, b.height);
  face(1, b.y1, 0, b.x0, b.x1, 2, 0.0, b.height);
  face(2, b.height, 0, b.x0, b.x1, 1, b.y0, b.y1);
  return nearest;
}

// A box (lower than the camera, so that its top shows) over the line at 1.75: every pixel whose
// rays all meet the box before the ground (by the faces' direct intersection) is the box's grey;
// every pixel whose rays all miss it is the same as without the box; the box hides parts of the
// marking and shows its top and its side.
TEST(RenderTest, ObstacleHidesWhatIsBehindIt) {
  Scenario plain = EdgeScenario(4, 0.5);
  Scenario scenario = plain;
  BoxLook box;
  box.x0 = 6.0;
  box.x1 = 30.0;
  box.y0 = 1.2;
  box.y1 = 2.6;
  box.height = 0.8;
  box.grey = 157.0;  // no mix of the ground's 100, the sky's 180 and the marking's 220 in 16 rays
  scenario.appearance->obstacles = {box};
  const GroundFromCamera pose = EdgePose();
  const GreyImage<float> with = GroundRenderer(scenario).Shade(pose, 0.0);
  const GreyImage<float> without = GroundRenderer(plain).Shade(pose, 0.0);
  const CameraIntrinsics& camera = scenario.camera;
  const Eigen::Vector3d c = pose.translation;
  int on_box = 0, off_box = 0, over_marking = 0, top = 0, side = 0;
  constexpr int n = 5;  // n x n points across each pixel, its corners included
  for (int j = 0; j < camera.height; ++j) {
    std::vector<Eigen::Vector2d> raw;
    for (int i = 0; i < camera.width; ++i) {
      for (int p = 0; p < n; ++p) {
        for (int q = 0; q < n; ++q) {
          raw.emplace_back(i - 0.5 + p / (n - 1.0), j - 0.5 + q / (n - 1.0));
        }
      }
    }
    const std::vector<Eigen::Vector2d> ideal = UndistortPixels(camera, raw);
    for (int i = 0; i < camera.width; ++i) {
      int hits = 0;
      for (int k = 0; k < n * n; ++k) {
        const Eigen::Vector2d& u = ideal[static_cast<std::size_t>(i) * n * n + k];
        const Eigen::Vector3d d =
            pose.rotation *
            Eigen::Vector3d((u.x() - camera.cx) / camera.fx, (u.y() - camera.cy) / camera.fy, 1.0);
        const double ground =
            d.z() < 0.0 ? -c.z() / d.z() : std::numeric_limits<double>::infinity();
        const double face = NearestFace(c, d, box);
        if (face < ground) ++hits;
        if (k == n * n / 2 && face < ground) {
          const Eigen::Vector3d hit = c + face * d;
          (std::abs(hit.z() - box.height) < 1e-9 ? top : side) += 1;
          if (d.z() < 0.0 && std::abs((c + ground * d).y() - 1.75) < 0.075) ++over_marking;
        }
      }
      if (hits == n * n) {
        ASSERT_EQ(with.at(i, j), 157.0f) << "pixel (" << i << ", " << j << ") on the box";
        ++on_box;
      } else if (hits == 0) {
        ASSERT_EQ(with.at(i, j), without.at(i, j)) << "pixel (" << i << ", " << j << ") off it";
        ++off_box;
      }
    }
  }
  EXPECT_GT(on_box, 2000);
  EXPECT_GT(off_box, 50000);
  EXPECT_GT(over_marking, 50) << "the box hides the marking behind it";
  EXPECT_GT(top, 100);
  EXPECT_GT(side, 100);
}

TEST(RenderTest, CameraInsideAnObstacleIsRefused) {
  Scenario scenario = EdgeScenario(1, 0.25);
  BoxLook box;
  box.x0 = -1.0;
  box.x1 = 1.0;
  box.y0 = -1.0;
  box.y1 = 1.0;
  box.height = 2.0;
  scenario.appearance->obstacles = {box};
  const GroundRenderer renderer(scenario);
  try {
    renderer.Shade(EdgePose(), 0.0);
    ADD_FAILURE() << "a camera inside a box was rendered";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("appearance.obstacles[0]: the camera is inside", 0), 0u)
        << e.what();
  }
  EXPECT_NO_THROW(renderer.Shade(EdgePose(), 5.0));  // the camera 5 m farther along the road
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

Scenario SmallRoad(std::uint64_t seed) {
  Scenario s = ReadScenarioFile(testing::SourcePath("datasets/scenarios/render_road.json"));
  s.drive.frames = 2;
  s.camera.width = 320;
  s.camera.height = 180;
  s.camera.fx = s.camera.fy = 250.0;
  s.camera.cx = 160.0;
  s.camera.cy = 90.0;
  s.seed = seed;
  return s;
}

TEST(RenderTest, SameScenarioSameBytes) {
  const fs::path base = fs::path(::testing::TempDir()) / "render_test_same";
  fs::remove_all(base);
  RenderScenario(SmallRoad(7), (base / "a").string());
  RenderScenario(SmallRoad(7), (base / "b").string());
  RenderScenario(SmallRoad(8), (base / "c").string());
  int files = 0;
  for (const auto& entry : fs::directory_iterator(base / "a")) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(ReadBytes(entry.path()), ReadBytes(base / "b" / name)) << name;
    ++files;
  }
  EXPECT_EQ(files, 4);  // two images, the dataset and the camera
  // Another seed: other noise, other texture.
  EXPECT_NE(ReadBytes(base / "a" / "000000.jpg"), ReadBytes(base / "c" / "000000.jpg"));
}

TEST(RenderTest, DatasetHasTruthAndImagesNoLines) {
  const fs::path dir = fs::path(::testing::TempDir()) / "render_test_dataset";
  fs::remove_all(dir);
  const Scenario scenario = SmallRoad(3);
  RenderScenario(scenario, dir.string());
  const Dataset rendered = ReadDatasetFile((dir / "dataset.json").string());
  const Dataset simulated = Simulate(scenario);
  ASSERT_EQ(rendered.frames.size(), 2u);
  for (std::size_t k = 0; k < rendered.frames.size(); ++k) {
    const Frame& frame = rendered.frames[k];
    EXPECT_TRUE(frame.lines.empty());
    ASSERT_TRUE(frame.image.has_value());
    EXPECT_EQ(*frame.image, frame.id + ".jpg");
    ASSERT_TRUE(frame.truth.has_value());
    EXPECT_EQ(frame.truth->pitch, simulated.frames[k].truth->pitch);
    EXPECT_EQ(frame.truth->lateral, simulated.frames[k].truth->lateral);
    const cv::Mat image = cv::imread((dir / *frame.image).string(), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(image.cols, 320);
    EXPECT_EQ(image.rows, 180);
    EXPECT_EQ(image.channels(), 1);
  }
  EXPECT_FALSE(ReadBytes(dir / "dataset.json").find("\"lines\"") != std::string::npos);
  // The camera file beside them: the scenario's camera, bit for bit.
  const CameraIntrinsics camera = ReadCameraFile((dir / "camera.json").string());
  EXPECT_EQ(camera.width, scenario.camera.width);
  EXPECT_EQ(camera.height, scenario.camera.height);
  EXPECT_EQ(camera.fx, scenario.camera.fx);
  EXPECT_EQ(camera.fy, scenario.camera.fy);
  EXPECT_EQ(camera.cx, scenario.camera.cx);
  EXPECT_EQ(camera.cy, scenario.camera.cy);
  EXPECT_EQ(camera.distortion, scenario.camera.distortion);
  EXPECT_FALSE(camera.distortion.empty());
}

TEST(RenderTest, FailedRunLeavesNothing) {
  const fs::path dir = fs::path(::testing::TempDir()) / "render_test_failed";
  fs::remove_all(dir);
  Scenario scenario = SmallRoad(3);
  // A road whose profile drops the camera under the ground plane once the drive is under way
  // (the output folder made, frames written into it): the run fails, and no folder appears.
  scenario.road.type = RoadType::kSinusoids;
  Sinusoid wave;
  wave.amplitude = 5.0;
  wave.wavelength = 20.0;
  wave.phase_deg = 180.0;
  scenario.road.sinusoids = {wave};
  EXPECT_THROW(RenderScenario(scenario, dir.string()), InputError);
  EXPECT_FALSE(fs::exists(dir));
}

// The board on the floor: OpenCV finds its 9 x 6 inner corners where the truth projects them
// (board x along X, y along -Y from the first inner corner).
TEST(RenderTest, ChessboardCornersWhereTheTruthProjectsThem) {
  const Scenario scenario =
      ReadScenarioFile(testing::SourcePath("datasets/scenarios/render_board.json"));
  FrameSimulator simulator(scenario);
  const GroundRenderer renderer(scenario, simulator.true_offsets());
  FrameMotion motion;
  const Frame frame = simulator.Next(&motion);
  const GroundFromCamera pose =
      GroundFromCamera::FromPose(*frame.truth, simulator.header().camera_x);
  GreyImage<std::uint8_t> image = renderer.Render(pose, motion.ground_origin_x, 0);
  const cv::Mat mat(image.height, image.width, CV_8U, image.values.data());
  const BoardLook& board = *scenario.appearance->chessboard;
  std::vector<cv::Point2f> found;
  ASSERT_TRUE(cv::findChessboardCornersSB(mat, cv::Size(board.columns, board.rows), found,
                                          cv::CALIB_CB_ACCURACY));
  ASSERT_EQ(found.size(), 54u);
  double worst = 0.0;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.columns; ++c) {
      const Eigen::Vector2d ground =
          board.origin + Eigen::Vector2d(c * board.square, -r * board.square);
      const Eigen::Vector2d truth =
          DistortPixel(scenario.camera,
                       *ProjectGroundPoint(scenario.camera.K(), pose,
                                           ground - Eigen::Vector2d(motion.ground_origin_x, 0)));
      double nearest = 1e9;
      for (const cv::Point2f& p : found) {
        nearest = std::min(nearest, (Eigen::Vector2d(p.x, p.y) - truth).norm());
      }
      worst = std::max(worst, nearest);
    }
  }
  EXPECT_LT(worst, 0.15);
}

// ---- the dataset's frames from images ---------------------------------------------------------

TEST(DatasetImageTest, FrameWithImageAndNoLinesRoundTrips) {
  Dataset dataset = Simulate(SmallRoad(3));
  dataset.frames[0].lines.clear();
  dataset.frames[0].vanishing_points.clear();
  dataset.frames[0].image = "frame_000000.png";
  dataset.frames[1].image = "drive.mp4#120";
  dataset.frames[1].rejected = "a curve: points 3.2 px off their line";
  std::ostringstream out;
  WriteDataset(dataset, out);
  const std::string text = out.str();
  std::istringstream in(text);
  const Dataset read = ReadDataset(in, "d.json");
  ASSERT_EQ(read.frames.size(), dataset.frames.size());
  EXPECT_TRUE(read.frames[0].lines.empty());
  EXPECT_EQ(read.frames[0].image, dataset.frames[0].image);
  EXPECT_FALSE(read.frames[0].rejected.has_value());
  EXPECT_EQ(read.frames[1].image, dataset.frames[1].image);
  EXPECT_EQ(read.frames[1].rejected, dataset.frames[1].rejected);
  EXPECT_EQ(read.frames[1].lines.size(), dataset.frames[1].lines.size());
  std::ostringstream again;
  WriteDataset(read, again);
  EXPECT_EQ(again.str(), text);
  // Without an image a frame still needs its lines.
  dataset.frames[0].image.reset();
  std::ostringstream no_image;
  WriteDataset(dataset, no_image);
  std::string bad = no_image.str();
  std::istringstream bad_in(bad);
  EXPECT_NO_THROW(ReadDataset(bad_in, "d.json"));  // written as "lines": []
  const std::size_t at = bad.find("\"lines\": [],");
  ASSERT_NE(at, std::string::npos);
  bad.erase(at, std::string("\"lines\": [],").size());
  std::istringstream missing(bad);
  try {
    ReadDataset(missing, "d.json");
    ADD_FAILURE() << "a frame without image and lines was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frames[0].lines: missing required key"),
              std::string::npos)
        << e.what();
  }
  // An empty image is refused.
  dataset.frames[0].image = "";
  EXPECT_THROW(dataset.Check(), InputError);
}

}  // namespace
}  // namespace groundcal
