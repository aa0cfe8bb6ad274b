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

void Result::UpdateCounts() {
  summary.frames = static_cast<int>(frames.size());
  summary.ok = 0;
  for (const FrameResult& frame : frames) summary.ok += frame.ok ? 1 : 0;
  summary.failed = summary.frames - summary.ok;
}

}  // namespace groundcal
