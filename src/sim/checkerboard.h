// The checkerboard session of a scenario (CheckerboardOptions): the vehicle at rest, level on
// flat ground, and a board lying on the ground in `views` placements in front of the camera.
// Internal to the simulation layer.
#pragma once

#include "groundcal/dataset.h"
#include "observation.h"

namespace groundcal::sim {

// The session of c.scenario.checkerboard (which must be set), in the dataset's G whose camera X
// is `camera_x` (Dataset::camera_x). Its random numbers come from the streams
// kBoardPlacementStream and kBoardNoiseStream. Throws InputError when the reference board is not
// in view or a view cannot be placed.
Checkerboard SimulateCheckerboardSession(const Context& c, double camera_x);

}  // namespace groundcal::sim
