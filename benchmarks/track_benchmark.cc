// The online calibrator's Update (online.h), one core: three lines of 20 points per frame, a
// 100-frame window, the class C road of undulating_road.json at 20 frames per second. Each
// iteration is one frame's Update after the window is full (the first 200 frames are fed before
// the timing starts); the median and 99th percentile of its time are the counters.
//
//   build/benchmarks/track_benchmark [--benchmark_min_time=...]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "groundcal/online.h"
#include "groundcal/simulator.h"

namespace groundcal {
namespace {

Dataset Drive(int frames) {
  Scenario s = ReadScenarioFile(GROUNDCAL_SOURCE_DIR "/datasets/scenarios/undulating_road.json");
  s.checkerboard.reset();
  s.drive.fps = 20.0;
  s.drive.frames = frames;
  s.road.length = 2000.0;
  s.observation.points_per_line = 20;
  return Simulate(s);
}

void BM_TrackUpdate(benchmark::State& state) {
  static const Dataset drive = Drive(1400);
  OnlineOptions options;
  options.refine.loss = LossType::kHuber;
  options.window = static_cast<int>(state.range(0));
  options.change_frames = std::min(options.change_frames, options.window / 2);
  OnlineCalibrator calibrator(drive, options);
  std::size_t next = 0;
  for (; next < 200; ++next) calibrator.Update(drive.frames[next]);
  std::vector<double> ms;
  for (auto _ : state) {
    if (next == drive.frames.size()) {
      state.SkipWithError("the drive is too short for this many iterations");
      break;
    }
    const auto start = std::chrono::steady_clock::now();
    const OnlineEstimate e = calibrator.Update(drive.frames[next++]);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count());
    benchmark::DoNotOptimize(e);
  }
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p99_ms"] = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  state.counters["frames"] = static_cast<double>(ms.size());
}
BENCHMARK(BM_TrackUpdate)
    ->Arg(100)
    ->Arg(50)
    ->Arg(30)
    ->Iterations(1000)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace groundcal

BENCHMARK_MAIN();
