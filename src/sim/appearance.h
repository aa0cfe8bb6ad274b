// The scenario's `appearance` (how the ground looks, for groundcal render), internal to the
// simulation layer: its strict reader (scenario_reader.cc calls it) and its checks
// (Scenario::Check calls them). The keys are documented in datasets/README.md.
#pragma once

#include "groundcal/simulator.h"
#include "json_reader.h"

namespace groundcal::sim {

// Reads the `appearance` object; unknown keys are refused with their JSON path.
Appearance ReadAppearance(internal::ObjectReader object);

// Throws InputError "appearance.<key>: <what>" for a value out of range, a `markings` entry that
// names no line set or has not one `lines` entry per offset, or a camera too large to render
// (more than kMaxRenderSamples sub-pixels).
void CheckAppearance(const Scenario& scenario);

// The sub-pixels of one image (width x height x s^2) that a renderer may hold rays for.
constexpr double kMaxRenderSamples = 1e8;

}  // namespace groundcal::sim
