// Internal: the loop that every per-frame method shares (SolveDataset, SolveOpenCvPnp). Each
// frame is solved on its own; a frame that cannot be (DegenerateError) gets its error and the
// others are still solved. The result is timed and counted.
#pragma once

#include <chrono>
#include <string>
#include <utility>

#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/result.h"

namespace groundcal::internal {

// One frame's result: `solve(frame, &frame_result)` fills the pose (and rms_px), or throws
// DegenerateError, whose reason the result then holds.
template <typename SolveOne>
FrameResult SolveOneFrame(const Frame& frame, SolveOne solve) {
  FrameResult fr;
  fr.id = frame.id;
  try {
    solve(frame, &fr);
    fr.ok = true;
  } catch (const DegenerateError& e) {
    fr = FrameResult();
    fr.id = frame.id;
    fr.error = e.what();
  }
  return fr;
}

// `solve(frame, &frame_result)` fills the pose (and rms_px) of one frame, or throws
// DegenerateError.
template <typename SolveOne>
Result SolveEachFrame(const Dataset& dataset, const std::string& method,
                      const std::string& dataset_name, SolveOne solve) {
  const auto start = std::chrono::steady_clock::now();
  Result result;
  result.dataset = dataset_name;
  result.method = method;
  for (const Frame& frame : dataset.frames) result.frames.push_back(SolveOneFrame(frame, solve));
  result.UpdateCounts();
  result.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace groundcal::internal
