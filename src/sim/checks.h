// The checks of the simulation's options (Scenario::Check, RoadOptions::Check), internal to the
// simulation layer. Every failure is an InputError "<scenario key>: <what is wrong>", e.g.
// "drive.fps: must be a finite number > 0, got 0"; the scenario reader puts the source in front.
#pragma once

#include <cmath>
#include <string>

#include "groundcal/error.h"
#include "json_reader.h"

namespace groundcal::sim {

// Throws InputError "<path>: <what>".
[[noreturn]] inline void Fail(const std::string& path, const std::string& what) {
  throw InputError(path + ": " + what);
}

inline void CheckFinite(const std::string& path, double value) {
  if (!std::isfinite(value)) Fail(path, "must be finite, got " + internal::FormatNumber(value));
}

inline void CheckPositive(const std::string& path, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    Fail(path, "must be a finite number > 0, got " + internal::FormatNumber(value));
  }
}

inline void CheckNonNegative(const std::string& path, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    Fail(path, "must be a finite number >= 0, got " + internal::FormatNumber(value));
  }
}

}  // namespace groundcal::sim
