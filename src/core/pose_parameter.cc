#include "groundcal/pose_parameter.h"

#include <cmath>

#include "groundcal/enum_names.h"

namespace groundcal {
namespace {

constexpr EnumName<PoseParameter> kNames[] = {{PoseParameter::kYaw, "yaw"},
                                              {PoseParameter::kPitch, "pitch"},
                                              {PoseParameter::kRoll, "roll"},
                                              {PoseParameter::kHeight, "height"},
                                              {PoseParameter::kLateral, "lateral"}};

}  // namespace

const char* PoseParameterName(PoseParameter parameter) { return NameOf(kNames, parameter); }

const char* PoseParameterUnit(PoseParameter parameter) { return IsAngle(parameter) ? "deg" : "m"; }

std::optional<PoseParameter> FindPoseParameter(const std::string& name) {
  for (const EnumName<PoseParameter>& entry : kNames) {
    if (name == entry.name) return entry.value;
  }
  return std::nullopt;
}

double& Get(GroundPose& pose, PoseParameter parameter) {
  switch (parameter) {
    case PoseParameter::kYaw:
      return pose.yaw;
    case PoseParameter::kPitch:
      return pose.pitch;
    case PoseParameter::kRoll:
      return pose.roll;
    case PoseParameter::kHeight:
      return pose.height;
    case PoseParameter::kLateral:
      break;
  }
  return pose.lateral;
}

double Get(const GroundPose& pose, PoseParameter parameter) {
  return Get(const_cast<GroundPose&>(pose), parameter);
}

bool IsFinite(const GroundPose& pose) {
  for (const PoseParameter p : kAllPoseParameters) {
    if (!std::isfinite(Get(pose, p))) return false;
  }
  return !pose.x || std::isfinite(*pose.x);
}

}  // namespace groundcal
