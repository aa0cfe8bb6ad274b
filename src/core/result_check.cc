// The rules of a result (dataset-format.md, "Result"): Result::Check and FrameResult::Check. The
// reader (src/io/result_io.cc) parses and then calls Result::Check.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "check_util.h"
#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/result.h"

namespace groundcal {
namespace {

using internal::CheckFiniteInput;
using internal::CheckMinimumCount;
using internal::FailInput;
using internal::FormatDouble;
using internal::PathIndex;
using internal::PathKey;
using internal::Quoted;

void CheckNonNegative(const std::string& source, const std::string& path, double value) {
  CheckFiniteInput(source, path, value);
  if (value < 0.0) FailInput(source, path, "must be >= 0, got " + FormatDouble(value));
}

void CheckCount(const std::string& source, const std::string& path, int value) {
  if (value < 0) FailInput(source, path, "must be >= 0, got " + std::to_string(value));
}

// A pose of a result: plausible, as a dataset's truth is (internal::CheckGroundPose).
void CheckPose(const std::string& source, const std::string& path, const GroundPose& pose) {
  internal::CheckGroundPose(source, path, pose);
}

// A sigma: every number >= 0, except those named in `unobservable`, which have none: NaN ("not
// observed"; null in a file).
void CheckSigma(const std::string& source, const std::string& path, const GroundPose& sigma,
                const std::vector<std::string>& unobservable = {}, bool of_mount = false) {
  for (const PoseParameter p : kAllPoseParameters) {
    const char* key = PoseParameterName(p);
    const double value = Get(sigma, p);
    if (std::find(unobservable.begin(), unobservable.end(), key) != unobservable.end()) {
      if (!std::isnan(value)) {
        FailInput(source, PathKey(path, key),
                  "is listed in mount.unobservable, so its sigma is NaN (not observed), got " +
                      FormatDouble(value));
      }
      continue;
    }
    if (of_mount && std::isnan(value)) {
      FailInput(source, PathKey(path, key),
                "NaN (not observed) is only for a number listed in mount.unobservable");
    }
    CheckNonNegative(source, PathKey(path, key), value);
  }
  if (sigma.x) CheckNonNegative(source, PathKey(path, "x"), *sigma.x);
}

}  // namespace

void FrameResult::Check(const std::string& source, const std::string& path) const {
  if (id.empty()) FailInput(source, PathKey(path, "id"), "must not be empty");
  if (ok) CheckPose(source, PathKey(path, "pose"), pose);
  if (pose_closed_form) CheckPose(source, PathKey(path, "pose_closed_form"), *pose_closed_form);
  if (sigma) CheckSigma(source, PathKey(path, "sigma"), *sigma);
  if (rms_px) CheckNonNegative(source, PathKey(path, "rms_px"), *rms_px);
  if (inliers) CheckCount(source, PathKey(path, "inliers"), *inliers);
  if (!warnings.empty() && !ok) {
    FailInput(source, PathKey(path, "warnings"), "allowed only when status is \"ok\"");
  }
  for (std::size_t k = 0; k < warnings.size(); ++k) {
    if (warnings[k].empty()) {
      FailInput(source, PathIndex(PathKey(path, "warnings"), k), "must not be empty");
    }
  }
}

void Result::Check(const std::string& source) const {
  if (method.empty()) FailInput(source, "method", "must not be empty");
  std::map<std::string, std::size_t> frame_of_id;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const std::string path = PathIndex("frames", k);
    frames[k].Check(source, path);
    const auto [it, inserted] = frame_of_id.emplace(frames[k].id, k);
    if (!inserted) {
      // The id as JSON writes it; ids of a result come from a file or a dataset.
      FailInput(source, PathKey(path, "id"),
                "frame id \"" + it->first + "\" is also frames[" + std::to_string(it->second) +
                    "]: ids must be unique");
    }
  }
  if (mount) {
    CheckPose(source, "mount", *mount);
    if (mount_unobservable.size() > 5) {
      FailInput(source, "mount.unobservable",
                "expected an array of at most 5 elements, got " +
                    std::to_string(mount_unobservable.size()));
    }
    std::set<std::string> seen;
    for (std::size_t k = 0; k < mount_unobservable.size(); ++k) {
      const std::string& key = mount_unobservable[k];
      const std::string path = PathIndex("mount.unobservable", k);
      if (!FindPoseParameter(key)) {
        FailInput(source, path,
                  "expected one of yaw, pitch, roll, height, lateral, got \"" + key + "\"");
      }
      if (!seen.insert(key).second) FailInput(source, path, Quoted(key) + " is listed twice");
    }
  } else if (!mount_unobservable.empty()) {
    FailInput(source, "mount.unobservable", "a result without a mount has no unobservable mount");
  }
  if (mount_sigma) {
    if (!mount) FailInput(source, "mount.sigma", "a result without a mount has no mount sigma");
    CheckSigma(source, "mount.sigma", *mount_sigma, mount_unobservable, /*of_mount=*/true);
  }
  if (intrinsics) {
    for (const auto& [key, value] :
         {std::pair<const char*, double>{"fx", intrinsics->fx}, {"fy", intrinsics->fy}}) {
      CheckFiniteInput(source, PathKey("intrinsics", key), value);
      if (!(value > 0.0)) {
        FailInput(source, PathKey("intrinsics", key), "must be > 0, got " + FormatDouble(value));
      }
    }
    CheckFiniteInput(source, "intrinsics.cx", intrinsics->cx);
    CheckFiniteInput(source, "intrinsics.cy", intrinsics->cy);
  }
  std::map<std::string, std::size_t> set_of_name;
  for (std::size_t k = 0; k < line_offsets.size(); ++k) {
    const auto& [name, values] = line_offsets[k];
    if (name.empty()) FailInput(source, "line_offsets", "a line set's name must not be empty");
    // Set names are written as keys of `line_offsets`.
    const std::string path = "line_offsets." + name;
    if (!set_of_name.emplace(name, k).second) {
      FailInput(source, path, "line set \"" + name + "\" is listed twice");
    }
    CheckMinimumCount(source, path, values.size(), 2);
    for (std::size_t j = 0; j < values.size(); ++j) {
      CheckFiniteInput(source, PathIndex(path, j), values[j]);
    }
  }
  CheckCount(source, "summary.frames", summary.frames);
  CheckCount(source, "summary.ok", summary.ok);
  CheckCount(source, "summary.failed", summary.failed);
  CheckNonNegative(source, "summary.seconds", summary.seconds);
}

std::string ImplausiblePose(const GroundPose& pose) {
  try {
    internal::CheckGroundPose("the pose", "", pose);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace groundcal
