// The closed form against cv::solvePnP on one frame: geometry.md's worked example (K fx = fy =
// 480, cx = 320, cy = 240, 640x480; yaw 1, pitch -10, roll 0.5 deg, height 0.6 m, lateral 0.3 m;
// lines at Y = -1.22, 0, 1.22; 20 points per line at X = 2..20 m, those inside the image; seeded
// Gaussian noise of 0.5 px). Everything is timed end to end from raw pixels:
//
//   BM_ClosedForm_*   UndistortPixels + SolveLineSet (the undistortion is a no-op without
//                     distortion, but it is still called)
//   BM_SolvePnP_*     cv::solvePnP on the same points with their ground coordinates (X, Y, 0),
//                     the raw pixels, K and the case's distortion
//
// Without distortion the raw pixels are the ideal ones; with distortion they are distorted with
// opencv-doc's left_intrinsics.yml coefficients (DistortPixels).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "fixtures/worked_example.h"
#include "groundcal/camera.h"
#include "groundcal/closed_form.h"
#include "groundcal/pose.h"
#include "groundcal/projection.h"

namespace groundcal {
namespace {

constexpr double kSigma = 0.5;  // px
constexpr uint64_t kSeed = 42;
const std::vector<double> kOffsets = fixtures::WorkedExampleOffsets();  // Y of the lines, m
const char* const kDistortionFile = "/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml";

// One frame: the raw pixels of each line and the ground points they show.
struct BenchFrame {
  CameraIntrinsics camera;
  std::vector<std::vector<Eigen::Vector2d>> raw;  // per line
  // solvePnP's inputs, all lines together.
  std::vector<cv::Point3d> object_points;
  std::vector<cv::Point2d> image_points;
  cv::Matx33d k;
  cv::Mat distortion;  // empty without distortion
};

using fixtures::WorkedExamplePose;

CameraIntrinsics WorkedExampleCamera(bool with_distortion) {
  CameraIntrinsics c = fixtures::WorkedExampleCamera();
  if (with_distortion) c.distortion = ReadOpenCvIntrinsics(kDistortionFile).distortion;
  return c;
}

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "closed_form_benchmark: %s\n", what.c_str());
  std::exit(1);
}

BenchFrame MakeFrame(bool with_distortion) {
  BenchFrame f;
  f.camera = WorkedExampleCamera(with_distortion);
  const Eigen::Matrix3d K = f.camera.K();
  const GroundFromCamera pose = GroundFromCamera::FromPose(WorkedExamplePose());
  // The same noise in both cases: the distorted frame is the undistorted one seen through the
  // lens.
  std::mt19937_64 rng(kSeed);
  std::normal_distribution<double> noise(0.0, kSigma);
  for (double y : kOffsets) {
    std::vector<Eigen::Vector2d> ideal;
    for (int i = 0; i < 20; ++i) {
      const double x = 2.0 + 18.0 * i / 19.0;
      const auto pixel = ProjectGroundPoint(K, pose, Eigen::Vector2d(x, y));
      if (!pixel || pixel->x() < 0.0 || pixel->y() < 0.0 || pixel->x() > f.camera.width - 1 ||
          pixel->y() > f.camera.height - 1) {
        continue;
      }
      const Eigen::Vector2d noisy = *pixel + Eigen::Vector2d(noise(rng), noise(rng));
      ideal.push_back(noisy);
      f.object_points.emplace_back(x, y, 0.0);
    }
    const std::vector<Eigen::Vector2d> raw = DistortPixels(f.camera, ideal);
    for (const auto& p : raw) f.image_points.emplace_back(p.x(), p.y());
    f.raw.push_back(raw);
  }
  f.k = cv::Matx33d(K(0, 0), 0.0, K(0, 2), 0.0, K(1, 1), K(1, 2), 0.0, 0.0, 1.0);
  if (with_distortion) f.distortion = cv::Mat(f.camera.distortion, /*copyData=*/true);
  return f;
}

// The closed form from raw pixels: undistort all of the frame's pixels, then solve.
ClosedFormSolution SolveClosedForm(const BenchFrame& f) {
  std::vector<Eigen::Vector2d> raw;
  for (const auto& line : f.raw) raw.insert(raw.end(), line.begin(), line.end());
  const std::vector<Eigen::Vector2d> ideal = UndistortPixels(f.camera, raw);
  LineSetView view;
  view.name = "lanes";
  view.offsets = kOffsets;
  size_t next = 0;
  for (const auto& line : f.raw) {
    view.points.emplace_back(ideal.begin() + next, ideal.begin() + next + line.size());
    next += line.size();
  }
  return SolveLineSet(f.camera.K(), view, /*camera_x=*/0.0, std::nullopt);
}

GroundFromCamera SolvePnP(const BenchFrame& f, int method) {
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(f.object_points, f.image_points, f.k, f.distortion, rvec, tvec, false,
                    method)) {
    Fail("solvePnP failed");
  }
  OpenCvExtrinsics e;
  e.rvec = Eigen::Vector3d(rvec[0], rvec[1], rvec[2]);
  e.tvec = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  return FromOpenCv(e);
}

// Every solver must give a sensible pose on the frame before it is timed (0.5 px of noise
// moves the closed form by well under a degree and a few centimetres).
void CheckPose(const GroundFromCamera& estimate, const std::string& what) {
  const GroundFromCamera truth = GroundFromCamera::FromPose(WorkedExamplePose());
  const double angle = RotationDifferenceDeg(estimate.rotation, truth.rotation);
  const double height = std::abs(estimate.translation.z() - truth.translation.z());
  const double lateral = std::abs(estimate.translation.y() - truth.translation.y());
  if (!(angle < 1.0 && height < 0.05 && lateral < 0.05)) {
    Fail(what + ": pose off by " + std::to_string(angle) + " deg, height " +
         std::to_string(height) + " m, lateral " + std::to_string(lateral) + " m");
  }
}

const BenchFrame& Frame(bool with_distortion) {
  static const BenchFrame frames[2] = {MakeFrame(false), MakeFrame(true)};
  static const bool checked = [] {
    for (int d = 0; d < 2; ++d) {
      const std::string name = d ? "with distortion" : "without distortion";
      if (frames[d].raw.size() != kOffsets.size()) Fail(name + ": a line left the image");
      CheckPose(SolveClosedForm(frames[d]).pose, "closed form " + name);
      CheckPose(SolvePnP(frames[d], cv::SOLVEPNP_IPPE), "IPPE " + name);
      CheckPose(SolvePnP(frames[d], cv::SOLVEPNP_ITERATIVE), "ITERATIVE " + name);
      std::fprintf(stderr, "frame %s: %zu points\n", name.c_str(), frames[d].image_points.size());
    }
    return true;
  }();
  (void)checked;
  return frames[with_distortion ? 1 : 0];
}

void BM_ClosedForm(benchmark::State& state, bool with_distortion) {
  const BenchFrame& f = Frame(with_distortion);
  for (auto _ : state) {
    ClosedFormSolution s = SolveClosedForm(f);
    benchmark::DoNotOptimize(s);
  }
  state.counters["points"] = static_cast<double>(f.image_points.size());
}

void BM_SolvePnP(benchmark::State& state, bool with_distortion, int method) {
  const BenchFrame& f = Frame(with_distortion);
  for (auto _ : state) {
    cv::Vec3d rvec, tvec;
    const bool ok =
        cv::solvePnP(f.object_points, f.image_points, f.k, f.distortion, rvec, tvec, false, method);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(rvec);
    benchmark::DoNotOptimize(tvec);
  }
  state.counters["points"] = static_cast<double>(f.image_points.size());
}

void BM_ClosedForm_NoDistortion(benchmark::State& state) { BM_ClosedForm(state, false); }
void BM_ClosedForm_Distortion(benchmark::State& state) { BM_ClosedForm(state, true); }
void BM_SolvePnP_IPPE_NoDistortion(benchmark::State& state) {
  BM_SolvePnP(state, false, cv::SOLVEPNP_IPPE);
}
void BM_SolvePnP_IPPE_Distortion(benchmark::State& state) {
  BM_SolvePnP(state, true, cv::SOLVEPNP_IPPE);
}
void BM_SolvePnP_Iterative_NoDistortion(benchmark::State& state) {
  BM_SolvePnP(state, false, cv::SOLVEPNP_ITERATIVE);
}
void BM_SolvePnP_Iterative_Distortion(benchmark::State& state) {
  BM_SolvePnP(state, true, cv::SOLVEPNP_ITERATIVE);
}

BENCHMARK(BM_ClosedForm_NoDistortion);
BENCHMARK(BM_SolvePnP_IPPE_NoDistortion);
BENCHMARK(BM_SolvePnP_Iterative_NoDistortion);
BENCHMARK(BM_ClosedForm_Distortion);
BENCHMARK(BM_SolvePnP_IPPE_Distortion);
BENCHMARK(BM_SolvePnP_Iterative_Distortion);

}  // namespace
}  // namespace groundcal

#ifndef GROUNDCAL_SPEED_REPORT  // speed.cc has its own main
BENCHMARK_MAIN();
#endif
