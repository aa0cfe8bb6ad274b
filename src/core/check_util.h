// Internal to the library: the pieces that the input checks (Dataset::Check, Result::Check,
// CameraIntrinsics::Check; dataset_check.cc, result_check.cc, camera.cc) share, so that their
// messages have the readers' form
//
//   <source>: <path>: <what is wrong>
//
// with paths such as `frames[3].lines[1].points[7]` and numbers written as the JSON writer writes
// them ("0.1", "475.0", "1e+300", "nan"). Paths are built only when a check fails.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>

#include "groundcal/pose.h"

namespace groundcal::internal {

// The shortest decimal form of `value` that reads back to the same double, in nlohmann's layout
// (what the readers print): fixed point from 1e-4 to 1e15 with at least one decimal ("475.0",
// "0.001", "-0.0"), otherwise "1e+300", "1.5e-05"; "nan", "inf", "-inf".
std::string FormatDouble(double value);
// "[x, y]" with FormatDouble.
std::string FormatPair(const Eigen::Vector2d& pair);

// At most this many bytes of a user's string (a name, an id, a key) go into a message, so that a
// 100 MB name does not make a 100 MB message (the JSON readers' limit, json_reader.h).
constexpr std::size_t kMaxQuotedBytes = 60;
// `text` as JSON writes a string, for names in messages ("lanes"): quotes, backslashes and control
// characters escaped so that a message stays on one line; longer than kMaxQuotedBytes, its first
// bytes (cut between UTF-8 characters) and its length: "abc..."... (123456 bytes).
std::string Quoted(const std::string& text);

// `parent.key` (`key` when parent is empty) and `parent[index]`. Keys are plain identifiers.
std::string PathKey(const std::string& parent, const char* key);
std::string PathIndex(const std::string& parent, std::size_t index);

// Throws InputError "<source>: <path>: <what>" (path "(root)" when empty).
[[noreturn]] void FailInput(const std::string& source, const std::string& path,
                            const std::string& what);

// Fails with "must be finite, got nan" unless `value` is finite.
void CheckFiniteInput(const std::string& source, const std::string& path, double value);

// Fails unless `value` is finite and within kMaxGroundDistance (dataset.h) of 0: a length on the
// ground, in metres.
void CheckGroundDistance(const std::string& source, const std::string& path, double value);

// Fails with the readers' "expected an array of at least 2 elements, got 1" unless
// size >= min_size.
void CheckMinimumCount(const std::string& source, const std::string& path, std::size_t size,
                       std::size_t min_size);

// The plausible range of a pose's angles, deg: yaw and roll within ±360, pitch within ±90 (the
// range of the optical axis's elevation; ±90 itself is a camera looking straight down or up).
constexpr double kMaxPoseAngle = 360.0;
constexpr double kMaxPosePitch = 90.0;

// A pose given as input (a dataset frame's truth, a target's mount_guess, a result's poses):
// finite numbers, yaw and roll within kMaxPoseAngle, pitch within kMaxPosePitch, height > 0,
// height, lateral and x within kMaxGroundDistance; fails at `<path>.<number>`.
void CheckGroundPose(const std::string& source, const std::string& path, const GroundPose& pose);

}  // namespace groundcal::internal
