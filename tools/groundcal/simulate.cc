// groundcal simulate: a scenario file to a dataset with the truth in every frame.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <ostream>

#include "cli.h"
#include "groundcal/dataset.h"
#include "groundcal/output_file.h"
#include "groundcal/simulator.h"

DEFINE_string(scenario, "", "simulate: the scenario file (JSON, see datasets/README.md)");

namespace groundcal::cli {
namespace {

// Drives of at least this many frames report their progress every tenth.
constexpr int kProgressFrames = 100000;

int RunSimulate() {
  RequireFlag(FLAGS_scenario, "scenario");
  RequireFlag(FLAGS_out, "out");
  RefuseOutputOverInput({{"--scenario", FLAGS_scenario}}, {{"--out", FLAGS_out}});
  const Scenario scenario = ReadScenarioFile(FLAGS_scenario);
  // Frame by frame into a temporary file, renamed over --out once every frame is written and
  // checked: the memory does not grow with the drive, and a failure leaves --out as it was.
  FrameSimulator simulator(scenario);
  const int frames = simulator.frames();
  const int progress_every = std::max(frames / 10, 1);
  const bool show_progress = frames >= kProgressFrames;
  WriteFileAtomically(FLAGS_out, [&](std::ostream& out) {
    DatasetWriter writer(simulator.header(), out, FLAGS_out);
    while (simulator.HasNext()) {
      writer.Add(simulator.Next());
      if (show_progress && writer.frames() % progress_every == 0) {
        LOG(INFO) << "simulated " << writer.frames() << " of " << frames << " frames";
      }
    }
    writer.Finish();
  });
  LOG(INFO) << "simulated " << frames << " frames from " << FLAGS_scenario << " -> " << FLAGS_out;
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
