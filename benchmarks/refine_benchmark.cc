// The refinement of many frames against a loop of cv::solvePnP over the same frames, on
// geometry.md's worked example (K fx = fy = 480, cx = 320, cy = 240, 640x480, no distortion;
// lines at Y = -1.22, 0, 1.22; 20 points per line at X = 2..20 m, those inside the image; seeded
// Gaussian noise of 0.5 px). Each frame's pose is the worked example's (yaw 1, pitch -10,
// roll 0.5 deg, height 0.6 m, lateral 0.3 m) moved a little, as a car's body moves: seeded
// Gaussian wander of 0.1 deg in yaw, pitch and roll, 3 mm in height and 5 mm in lateral. Frames
// are 1/30 s apart. The datasets are built (and checked once) outside the timed loops.
//
//   Refine/<model>/covariance:<0|1>/frames:<n>/threads:<t>
//       groundcal::Refine with default options otherwise: closed-form seeding of every frame,
//       the Ceres solve and (covariance:1, the default) the covariance, end to end. Wall time
//       (UseRealTime), as threads matter.
//   ClosedFormSeeding/frames:<n>
//       groundcal::SolveDataset: the closed form of every frame from raw pixels, which is how
//       Refine seeds the frames (part of the Refine times above, shown apart).
//   SolvePnPLoop/frames:<n>
//       cv::solvePnP (SOLVEPNP_ITERATIVE, no distortion) on every frame in turn, with the
//       points' ground coordinates (X, Y, 0) known: what a per-frame PnP calibration would cost
//       if the positions along the lines were known (they are not, in groundcal's setting).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "fixtures/worked_example.h"
#include "groundcal/camera.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/projection.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"

namespace groundcal {
namespace {

constexpr double kSigma = 0.5;  // px
constexpr uint64_t kSeed = 42;
const std::vector<double> kOffsets = fixtures::WorkedExampleOffsets();  // Y of the lines, m
constexpr int kPointsPerLine = 20;
const std::vector<int> kFrameCounts = {10, 100, 1000, 10000};

using fixtures::WorkedExampleCamera;
using fixtures::WorkedExamplePose;

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "refine_benchmark: %s\n", what.c_str());
  std::exit(1);
}

// solvePnP's inputs for one frame, all lines together.
struct PnPFrame {
  std::vector<cv::Point3d> object_points;
  std::vector<cv::Point2d> image_points;
};

struct BenchData {
  Dataset dataset;
  std::vector<PnPFrame> pnp;
  cv::Matx33d k;
  int points = 0;  // over all frames
};

BenchData MakeData(int frames) {
  BenchData data;
  Dataset& d = data.dataset;
  d.camera = WorkedExampleCamera();
  d.camera_x = 0.0;
  LineSet lanes;
  lanes.name = "lanes";
  lanes.direction_deg = 0.0;
  lanes.offsets = kOffsets;
  d.line_sets.push_back(lanes);
  const Eigen::Matrix3d K = d.camera.K();
  data.k = cv::Matx33d(K(0, 0), 0.0, K(0, 2), 0.0, K(1, 1), K(1, 2), 0.0, 0.0, 1.0);

  // The same seed for every frame count: the first n frames of a longer run are the same.
  std::mt19937_64 rng(kSeed);
  std::normal_distribution<double> noise(0.0, kSigma);
  std::normal_distribution<double> wander_deg(0.0, 0.1);
  std::normal_distribution<double> wander_height(0.0, 0.003);
  std::normal_distribution<double> wander_lateral(0.0, 0.005);
  for (int i = 0; i < frames; ++i) {
    GroundPose pose = WorkedExamplePose();
    pose.yaw += wander_deg(rng);
    pose.pitch += wander_deg(rng);
    pose.roll += wander_deg(rng);
    pose.height += wander_height(rng);
    pose.lateral += wander_lateral(rng);
    const GroundFromCamera g = GroundFromCamera::FromPose(pose, d.camera_x);
    Frame f;
    f.id = std::to_string(i);
    f.time = i / 30.0;
    f.truth = pose;
    PnPFrame pnp;
    for (size_t k = 0; k < kOffsets.size(); ++k) {
      LineObservation obs;
      obs.set = lanes.name;
      obs.index = static_cast<int>(k);
      for (int j = 0; j < kPointsPerLine; ++j) {
        const double x = 2.0 + 18.0 * j / (kPointsPerLine - 1);
        const auto pixel = ProjectGroundPoint(K, g, Eigen::Vector2d(x, kOffsets[k]));
        if (!pixel || pixel->x() < 0.0 || pixel->y() < 0.0 || pixel->x() > d.camera.width - 1 ||
            pixel->y() > d.camera.height - 1) {
          continue;
        }
        const Eigen::Vector2d noisy = *pixel + Eigen::Vector2d(noise(rng), noise(rng));
        obs.points.push_back(noisy);
        pnp.object_points.emplace_back(x, kOffsets[k], 0.0);
        pnp.image_points.emplace_back(noisy.x(), noisy.y());
      }
      if (obs.points.size() < 2) Fail("frame " + f.id + ": a line left the image");
      f.lines.push_back(obs);
    }
    data.points += static_cast<int>(pnp.image_points.size());
    d.frames.push_back(f);
    data.pnp.push_back(pnp);
  }
  return data;
}

// One dataset per frame count, built on first use (outside any timed loop).
const BenchData& Data(int frames) {
  static std::map<int, std::unique_ptr<BenchData>> cache;
  auto& entry = cache[frames];
  if (!entry) entry = std::make_unique<BenchData>(MakeData(frames));
  return *entry;
}

RefineOptions Options(RefineModel model, bool covariance, int threads) {
  RefineOptions o;
  o.model = model;
  o.covariance = covariance;
  o.threads = threads;
  return o;
}

// The refinement must have solved every frame sensibly: 0.5 px of noise on ~60 points moves a
// frame by a fraction of a degree and a centimetre or two; the mount model shares the mount, so
// its frames are as good or better.
std::string CheckResult(const BenchData& data, const Result& result, bool covariance) {
  const Dataset& d = data.dataset;
  if (result.summary.ok != static_cast<int>(d.frames.size())) {
    return std::to_string(result.summary.ok) + " of " + std::to_string(d.frames.size()) +
           " frames refined";
  }
  for (size_t i = 0; i < d.frames.size(); ++i) {
    const FrameResult& f = result.frames[i];
    const GroundFromCamera estimate = GroundFromCamera::FromPose(f.pose, d.camera_x);
    const GroundFromCamera truth = GroundFromCamera::FromPose(*d.frames[i].truth, d.camera_x);
    const double angle = RotationDifferenceDeg(estimate.rotation, truth.rotation);
    const double height = std::abs(f.pose.height - d.frames[i].truth->height);
    const double lateral = std::abs(f.pose.lateral - d.frames[i].truth->lateral);
    if (!(angle < 1.0 && height < 0.05 && lateral < 0.05)) {
      return "frame " + f.id + " off by " + std::to_string(angle) + " deg, height " +
             std::to_string(height) + " m, lateral " + std::to_string(lateral) + " m";
    }
    if (covariance != f.sigma.has_value()) return "frame " + f.id + ": sigma not as asked";
  }
  return "";
}

void BM_Refine(benchmark::State& state, RefineModel model, bool covariance) {
  const int frames = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const BenchData& data = Data(frames);
  const RefineOptions options = Options(model, covariance, threads);
  Result result;
  for (auto _ : state) {
    result = Refine(data.dataset, options);
    benchmark::DoNotOptimize(result);
  }
  const std::string error = CheckResult(data, result, covariance);
  if (!error.empty()) state.SkipWithError(error.c_str());
  state.counters["frames"] = frames;
  state.counters["points"] = data.points;
  state.counters["time_per_frame"] = benchmark::Counter(
      frames, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert,
      benchmark::Counter::kIs1000);
}

void BM_ClosedFormSeeding(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  const BenchData& data = Data(frames);
  Result result;
  for (auto _ : state) {
    result = SolveDataset(data.dataset);
    benchmark::DoNotOptimize(result);
  }
  if (result.summary.ok != frames) state.SkipWithError("the closed form failed on some frame");
  state.counters["frames"] = frames;
  state.counters["points"] = data.points;
  state.counters["time_per_frame"] = benchmark::Counter(
      frames, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert,
      benchmark::Counter::kIs1000);
}

void BM_SolvePnPLoop(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  const BenchData& data = Data(frames);
  // Check once that solvePnP solves these frames.
  for (int i = 0; i < frames; ++i) {
    cv::Vec3d rvec, tvec;
    if (!cv::solvePnP(data.pnp[i].object_points, data.pnp[i].image_points, data.k, cv::Mat(), rvec,
                      tvec, false, cv::SOLVEPNP_ITERATIVE)) {
      state.SkipWithError(("solvePnP failed on frame " + std::to_string(i)).c_str());
      return;
    }
    OpenCvExtrinsics e;
    e.rvec = Eigen::Vector3d(rvec[0], rvec[1], rvec[2]);
    e.tvec = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
    const GroundFromCamera truth = GroundFromCamera::FromPose(*data.dataset.frames[i].truth);
    if (!(RotationDifferenceDeg(FromOpenCv(e).rotation, truth.rotation) < 1.0)) {
      state.SkipWithError(("solvePnP off on frame " + std::to_string(i)).c_str());
      return;
    }
  }
  for (auto _ : state) {
    for (int i = 0; i < frames; ++i) {
      cv::Vec3d rvec, tvec;
      const bool ok = cv::solvePnP(data.pnp[i].object_points, data.pnp[i].image_points, data.k,
                                   cv::Mat(), rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
      benchmark::DoNotOptimize(ok);
      benchmark::DoNotOptimize(rvec);
      benchmark::DoNotOptimize(tvec);
    }
  }
  state.counters["frames"] = frames;
  state.counters["points"] = data.points;
  state.counters["time_per_frame"] = benchmark::Counter(
      frames, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert,
      benchmark::Counter::kIs1000);
}

// Few enough iterations that 10000 frames take seconds, not minutes.
int IterationsFor(int frames) {
  if (frames <= 10) return 50;
  if (frames <= 100) return 10;
  if (frames <= 1000) return 3;
  return 1;
}

void RegisterAll() {
  for (int frames : kFrameCounts) {
    for (RefineModel model : {RefineModel::kPerFrame, RefineModel::kMount}) {
      for (bool covariance : {true, false}) {
        for (int threads : {1, 2}) {
          const std::string name = std::string("Refine/") + RefineModelName(model) +
                                   "/covariance:" + (covariance ? "1" : "0");
          benchmark::RegisterBenchmark(name.c_str(), BM_Refine, model, covariance)
              ->ArgNames({"frames", "threads"})
              ->Args({frames, threads})
              ->Iterations(IterationsFor(frames))
              ->Unit(benchmark::kMillisecond)
              ->UseRealTime();
        }
      }
    }
    benchmark::RegisterBenchmark("ClosedFormSeeding", BM_ClosedFormSeeding)
        ->ArgName("frames")
        ->Arg(frames)
        ->Iterations(IterationsFor(frames))
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("SolvePnPLoop", BM_SolvePnPLoop)
        ->ArgName("frames")
        ->Arg(frames)
        ->Iterations(IterationsFor(frames))
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace

// For speed.cc, which runs these with the closed-form benchmarks.
void RegisterRefineBenchmarks() { RegisterAll(); }

}  // namespace groundcal

#ifndef GROUNDCAL_SPEED_REPORT  // speed.cc has its own main
int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  groundcal::RegisterRefineBenchmarks();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
#endif
