// groundcal render: a scenario's drive as images with exact truth, and their dataset.
#include "groundcal/render.h"

#include <gflags/gflags.h>
#include <glog/logging.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>

#include "cli.h"
#include "groundcal/simulator.h"

DECLARE_string(scenario);  // simulate.cc

namespace groundcal::cli {
namespace {

int RunRender() {
  RequireFlag(FLAGS_scenario, "scenario");
  RequireFlag(FLAGS_out, "out");
  RefuseOutputOverInput({{"--scenario", FLAGS_scenario}}, {{"--out", FLAGS_out}});
  const Scenario scenario = ReadScenarioFile(FLAGS_scenario);
  // Every file of the folder against the scenario, before anything is written: ID.png or ID.jpg
  // per frame (six digits), dataset.json, camera.json.
  OutputCheck check({{"--scenario", FLAGS_scenario}});
  const std::string folder = FLAGS_out + "/";
  for (const char* name : {"dataset.json", "camera.json"})
    check.RefuseInput({"--out", folder + name});
  for (int k = 0; k < scenario.drive.frames; ++k) {
    char id[32];
    std::snprintf(id, sizeof id, "%06d", k);
    for (const char* extension : {".png", ".jpg"}) {
      check.RefuseInput({"--out", folder + id + extension});
    }
  }
  // Progress on a terminal only, once a second at most.
  const bool terminal = isatty(STDERR_FILENO) != 0;
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  RenderScenario(scenario, FLAGS_out, [&](int done, int total) {
    const auto now = std::chrono::steady_clock::now();
    if (!terminal || (now - last < std::chrono::seconds(1) && done < total)) return;
    last = now;
    const double seconds = std::chrono::duration<double>(now - start).count();
    std::fprintf(stderr, "\rrendered %d of %d frames, %.2f s per frame", done, total,
                 seconds / done);
    if (done == total) std::fprintf(stderr, "\n");
  });
  LOG(INFO) << "rendered " << scenario.drive.frames << " frames from " << FLAGS_scenario << " -> "
            << FLAGS_out;
  return kExitOk;
}

}  // namespace

const Verb& RenderVerb() {
  static const Verb verb = {
      "render",
      "groundcal render --scenario S --out DIR",
      "groundcal render --scenario datasets/scenarios/render_road.json --out road",
      {"scenario", "out"},
      &RunRender};
  return verb;
}

}  // namespace groundcal::cli
