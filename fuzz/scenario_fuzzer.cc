// Fuzz harness: the scenario reader (ReadScenario), then the simulation of what it accepted.
// The dataset the simulator makes must hold finite numbers only and pass the dataset reader
// (written, read back, written again to the same bytes): `simulate` writes it for `solve`.
//
// The counts that make a simulation long by design (frames, checkerboard views, points per
// line, the length of an ISO 8608 profile) are capped so that one run stays in milliseconds;
// everything else goes to the simulator as read.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <sstream>

#include "fuzz_common.h"
#include "groundcal/simulator.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace groundcal;
  Scenario scenario;
  bool read = false;
  fuzz::ExpectOnlyGroundcalErrors("ReadScenario", [&] {
    std::istringstream in(fuzz::AsText(data, size));
    scenario = ReadScenario(in, "input");
    read = true;
  });
  if (!read) return 0;
  scenario.drive.frames = std::min(scenario.drive.frames, 3);
  scenario.observation.points_per_line = std::min(scenario.observation.points_per_line, 50);
  if (scenario.checkerboard)
    scenario.checkerboard->views = std::min(scenario.checkerboard->views, 2);
  scenario.road.length = std::min(scenario.road.length, 2000.0);
  fuzz::ExpectOnlyGroundcalErrors("Simulate", [&] {
    const Dataset dataset = Simulate(scenario);
    fuzz::CheckDatasetNumbers(dataset, "Simulate");
    fuzz::CheckDatasetRoundTrip(dataset, "Simulate");
  });
  return 0;
}
