// Speed of `groundcal detect` on one rendered 1280x720 road frame (render_road: four lanes, two
// dashed, distortion, blur, noise, JPEG 90), next to OpenCV's line segment detector and its fast
// line detector (which detect runs) on the same image. One thread (cv::setNumThreads(1)): the
// figure is one core's. Freed buffers kept for the next frame (KeepFrameBuffersAllocated), as
// `groundcal detect` keeps them: with glibc's defaults (GROUNDCAL_DEFAULT_MALLOC=1 in the
// environment) the whole-image search took 4.3 times as long (32.7 against 7.6 ms), in one run.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/fast_line_detector.hpp>
#include <string>

#include "groundcal/dataset.h"
#include "groundcal/detect.h"
#include "groundcal/render.h"
#include "groundcal/simulator.h"
#include "groundcal/target.h"

namespace groundcal {
namespace {

struct RoadFrame {
  Dataset rendered;
  Target target;
  cv::Mat image;  // frame 0
  cv::Mat next;   // frame 1, 1.5 m further (15 m/s, 10 frames a second)
};

const RoadFrame& Road() {
  static const RoadFrame frame = [] {
    cv::setNumThreads(1);
    if (!std::getenv("GROUNDCAL_DEFAULT_MALLOC")) KeepFrameBuffersAllocated();
    const std::string source = GROUNDCAL_SOURCE_DIR;
    const std::filesystem::path folder =
        std::filesystem::temp_directory_path() /
        ("groundcal_detect_benchmark_" + std::to_string(::getpid()));
    RenderScenario(ReadScenarioFile(source + "/datasets/scenarios/render_road.json"),
                   folder.string());
    RoadFrame f;
    f.rendered = ReadDatasetFile((folder / "dataset.json").string());
    f.target = ReadTargetFile(source + "/datasets/targets/render_road.json");
    f.image = cv::imread((folder / *f.rendered.frames[0].image).string(), cv::IMREAD_UNCHANGED);
    f.next = cv::imread((folder / *f.rendered.frames[1].image).string(), cv::IMREAD_UNCHANGED);
    std::filesystem::remove_all(folder);
    return f;
  }();
  return frame;
}

// With the target's mount guess as the prior (what the first frame of a run has).
void BM_DetectRoadFrame(benchmark::State& state) {
  const RoadFrame& road = Road();
  const Detector detector(road.rendered.camera, road.target);
  for (auto _ : state) {
    FrameDetection d = detector.Detect(road.image, "000000");
    if (d.frame.rejected) state.SkipWithError(d.frame.rejected->c_str());
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_DetectRoadFrame)->Unit(benchmark::kMillisecond);

// With the previous frame's pose (the closed form of this frame, as `detect` passes it on).
void BM_DetectRoadFrameWithPreviousPose(benchmark::State& state) {
  const RoadFrame& road = Road();
  const Detector detector(road.rendered.camera, road.target);
  const std::optional<GroundPose> previous = detector.Detect(road.image, "000000").closed_form;
  for (auto _ : state) {
    FrameDetection d = detector.Detect(road.image, "000001", previous);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_DetectRoadFrameWithPreviousPose)->Unit(benchmark::kMillisecond);

// The next frame searched in bands around the previous frame's lines (Detector::DetectNear, what
// `detect` does on 9 frames of 10 of a sequence). Fails when the band search fell back on the
// whole image: the figure would not be the band search's.
void BM_DetectNextRoadFrameInBands(benchmark::State& state) {
  const RoadFrame& road = Road();
  const Detector detector(road.rendered.camera, road.target);
  const FrameDetection previous = detector.Detect(road.image, "000000");
  for (auto _ : state) {
    FrameDetection d = detector.DetectNear(road.next, "000001", previous);
    if (d.frame.rejected) state.SkipWithError(d.frame.rejected->c_str());
    if (!d.band_search) state.SkipWithError("the band search fell back on the whole image");
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_DetectNextRoadFrameInBands)->Unit(benchmark::kMillisecond);

// OpenCV's LSD alone, as the issue measured it (standard refinement) and without refinement (as
// detect ran it before the fast line detector).
void BM_LineSegmentDetector(benchmark::State& state) {
  const RoadFrame& road = Road();
  const cv::Mat grey = ToGrey8(road.image);
  const cv::Ptr<cv::LineSegmentDetector> lsd =
      cv::createLineSegmentDetector(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    std::vector<cv::Vec4f> lines;
    lsd->detect(grey, lines);
    benchmark::DoNotOptimize(lines);
  }
}
BENCHMARK(BM_LineSegmentDetector)
    ->Arg(cv::LSD_REFINE_STD)
    ->Arg(cv::LSD_REFINE_NONE)
    ->Unit(benchmark::kMillisecond);

// OpenCV's fast line detector (ximgproc), as detect runs it: segments of 12 px or more, fitted to
// Canny's edges at 50.
void BM_FastLineDetector(benchmark::State& state) {
  const RoadFrame& road = Road();
  const cv::Mat grey = ToGrey8(road.image);
  const cv::Ptr<cv::ximgproc::FastLineDetector> fld =
      cv::ximgproc::createFastLineDetector(12, 1.414f, 50.0, 50.0, 3, false);
  for (auto _ : state) {
    std::vector<cv::Vec4f> lines;
    fld->detect(grey, lines);
    benchmark::DoNotOptimize(lines);
  }
}
BENCHMARK(BM_FastLineDetector)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace groundcal

BENCHMARK_MAIN();
