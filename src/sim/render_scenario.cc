// RenderScenario (render.h): the simulator's drive, each frame rendered from its true pose, the
// images, the dataset and the camera file written into one OutputFolder.
#include <sstream>
#include <string>

#include "groundcal/dataset.h"
#include "groundcal/output_file.h"
#include "groundcal/render.h"
#include "groundcal/simulator.h"
#include "json_reader.h"

namespace groundcal {

void RenderScenario(const Scenario& scenario, const std::string& out_dir,
                    const std::function<void(int, int)>& progress) {
  // The same drive, poses and true line offsets as `groundcal simulate`.
  FrameSimulator simulator(scenario);
  const GroundRenderer renderer(scenario, simulator.true_offsets());
  Dataset header = simulator.header();
  header.checkerboard.reset();  // the simulated corners are not in the images
  OutputFolder folder(out_dir);
  std::ostringstream text;
  DatasetWriter writer(header, text, folder.PathOf("dataset.json"));
  const int frames = simulator.frames();
  for (int i = 0; simulator.HasNext(); ++i) {
    FrameMotion motion;
    const Frame simulated = simulator.Next(&motion);
    // The image of exactly the pose the dataset gives (as a reader of the dataset builds it).
    const GroundFromCamera camera = GroundFromCamera::FromPose(*simulated.truth, header.camera_x);
    // Named by the frame's id alone: a detector that takes a frame's id from its image file's stem
    // gives the rendered frames' ids, and `evaluate` joins its result to this dataset's truth.
    const std::string name = simulated.id + "." + renderer.Extension();
    folder.Write(name, renderer.Encode(renderer.Render(camera, motion.ground_origin_x, i)));
    Frame frame;
    frame.id = simulated.id;
    frame.time = simulated.time;
    frame.lateral = simulated.lateral;
    frame.truth = simulated.truth;
    frame.image = name;
    writer.Add(frame);
    if (progress) progress(i + 1, frames);
  }
  writer.Finish();
  folder.Write("dataset.json", text.str());
  // The camera alone, as a camera file (a dataset's camera object) for `detect --camera`: the
  // dataset's own object, numbers as the dataset writes them.
  {
    internal::Json document = internal::ParseJson(text.str(), folder.PathOf("dataset.json"));
    const internal::ScopedJsonRelease release(document);
    folder.Write("camera.json", document.at("camera").dump(2) + "\n");
  }
  folder.Commit();
}

}  // namespace groundcal
