// The five numbers of a ground pose, in the one order that every block, prior, sigma, table and
// file of groundcal uses: yaw, pitch, roll (degrees), height, lateral (metres). The camera's X,
// observable only in some frames, is not one of them (GroundPose::x).
#pragma once

#include <array>
#include <optional>
#include <string>

#include "groundcal/pose.h"

namespace groundcal {

enum class PoseParameter { kYaw = 0, kPitch = 1, kRoll = 2, kHeight = 3, kLateral = 4 };

constexpr int kPoseParameterCount = 5;
constexpr std::array<PoseParameter, kPoseParameterCount> kAllPoseParameters = {
    PoseParameter::kYaw, PoseParameter::kPitch, PoseParameter::kRoll, PoseParameter::kHeight,
    PoseParameter::kLateral};

// The index of a parameter in a five-number block (0 to 4).
constexpr int Index(PoseParameter parameter) { return static_cast<int>(parameter); }

// Name as in files, flags and tables ("yaw", "pitch", "roll", "height", "lateral").
const char* PoseParameterName(PoseParameter parameter);
// Unit of the value in files and reports: "deg" for the angles, "m" for the lengths.
const char* PoseParameterUnit(PoseParameter parameter);
constexpr bool IsAngle(PoseParameter parameter) { return Index(parameter) < 3; }
// The parameter of that name, or nullopt.
std::optional<PoseParameter> FindPoseParameter(const std::string& name);

// The component of a pose (deg or m).
double Get(const GroundPose& pose, PoseParameter parameter);
double& Get(GroundPose& pose, PoseParameter parameter);

// True when every number of the pose (and x, where it has one) is finite.
bool IsFinite(const GroundPose& pose);

}  // namespace groundcal
