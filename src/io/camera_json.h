// Internal to the formats layer: the reader of a dataset's `camera` object, shared by the
// dataset reader (dataset_io.cc) and the camera files (camera_io.cc, ReadCameraFile), so that
// both read it alike.
#pragma once

#include "groundcal/camera.h"
#include "json_reader.h"

namespace groundcal::internal {

// The keys width, height, fx, fy, cx, cy (required) and distortion (optional) of `cursor`'s
// object, unknown keys refused (ObjectReader::Finish). Not checked: the caller calls
// CameraIntrinsics::Check (the dataset reader through Dataset::Check).
CameraIntrinsics ReadCameraJson(const JsonCursor& cursor);

}  // namespace groundcal::internal
