// Methods of the plain data types (dataset.h, result.h) that the geometry uses; their readers and
// writers are in src/io/.
#include <string>

#include "groundcal/dataset.h"
#include "groundcal/result.h"

namespace groundcal {

const LineSet* Dataset::FindLineSet(const std::string& name) const {
  for (const LineSet& set : line_sets) {
    if (set.name == name) return &set;
  }
  return nullptr;
}

const Dataset& WithoutRejectedFrames(const Dataset& dataset, Dataset* storage,
                                     std::size_t* rejected) {
  std::size_t count = 0;
  for (const Frame& frame : dataset.frames) count += frame.rejected ? 1 : 0;
  if (rejected) *rejected = count;
  if (count == 0) return dataset;
  storage->camera = dataset.camera;
  storage->camera_x = dataset.camera_x;
  storage->line_sets = dataset.line_sets;
  storage->checkerboard = dataset.checkerboard;
  storage->frames.clear();
  storage->frames.reserve(dataset.frames.size() - count);
  for (const Frame& frame : dataset.frames)
    if (!frame.rejected) storage->frames.push_back(frame);
  return *storage;
}

void Result::UpdateCounts() {
  summary.frames = static_cast<int>(frames.size());
  summary.ok = 0;
  for (const FrameResult& frame : frames) summary.ok += frame.ok ? 1 : 0;
  summary.failed = summary.frames - summary.ok;
}

}  // namespace groundcal
