// groundcal simulate: a scenario file to a dataset with the truth in every frame.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include "cli.h"
#include "groundcal/dataset.h"
#include "groundcal/simulator.h"

DEFINE_string(scenario, "", "simulate: the scenario file (JSON, see datasets/README.md)");

namespace groundcal::cli {
namespace {

int RunSimulate() {
  RequireFlag(FLAGS_scenario, "scenario");
  RequireFlag(FLAGS_out, "out");
  RefuseOutputOverInput({{"--scenario", FLAGS_scenario}}, {{"--out", FLAGS_out}});
  const Scenario scenario = ReadScenarioFile(FLAGS_scenario);
  const Dataset dataset = Simulate(scenario);
  WriteDatasetFile(dataset, FLAGS_out);
  LOG(INFO) << "simulated " << dataset.frames.size() << " frames from " << FLAGS_scenario << " -> "
            << FLAGS_out;
  return kExitOk;
}

}  // namespace

const Verb& SimulateVerb() {
  static const Verb verb = {
      "simulate",
      "groundcal simulate --scenario S --out D",
      "groundcal simulate --scenario datasets/scenarios/paper_track.json --out track.json",
      {"scenario", "out"},
      &RunSimulate};
  return verb;
}

}  // namespace groundcal::cli
