// The drive: where the vehicle is in each frame of a scenario. Internal to the simulation layer;
// the body on the road (VehicleOnRoad) and the camera on the body (CameraInRoadFrame) are in
// simulator.h.
#pragma once

#include "groundcal/road.h"
#include "groundcal/simulator.h"

namespace groundcal::sim {

// The time of frame `frame`, s: frame / fps.
double FrameTime(const DriveOptions& drive, int frame);

// The vehicle on `road` in frame `frame` of `drive`: the rear axle at start_x + speed t along X
// and at the lateral wander across, heading along its path plus the heading wander
// (ground_origin_x left 0).
FrameMotion DriveMotion(const RoadProfile& road, const VehicleOptions& vehicle,
                        const DriveOptions& drive, int frame);

}  // namespace groundcal::sim
