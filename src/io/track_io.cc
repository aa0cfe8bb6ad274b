// groundcal track's output: one JSON object per frame (track_estimate.h).
#include <cmath>
#include <string>

#include "groundcal/enum_names.h"
#include "groundcal/track_estimate.h"
#include "json_reader.h"

namespace groundcal {
namespace {

using internal::Json;

constexpr EnumName<TrackState> kTrackStateNames[] = {{TrackState::kCalibrating, "calibrating"},
                                                     {TrackState::kValid, "valid"},
                                                     {TrackState::kRecalibrating, "recalibrating"},
                                                     {TrackState::kInvalid, "invalid"}};

// A number, or null when it is not finite (a stream goes on where a file would refuse it).
Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// The five numbers of a pose, null where `absent` says.
Json PoseJson(const std::optional<GroundPose>& pose,
              const std::vector<PoseParameter>& absent = {}) {
  if (!pose) return nullptr;
  Json json = Json::object();
  for (const PoseParameter q : kAllPoseParameters) {
    bool is_absent = false;
    for (const PoseParameter a : absent) is_absent = is_absent || a == q;
    json[PoseParameterName(q)] = is_absent ? Json(nullptr) : Number(Get(*pose, q));
  }
  return json;
}

}  // namespace

const char* TrackStateName(TrackState state) { return NameOf(kTrackStateNames, state); }

std::string TrackEstimateJson(const OnlineEstimate& e) {
  Json json = Json::object();
  json["id"] = e.id;
  json["time"] = e.time ? Number(*e.time) : Json(nullptr);
  json["used"] = e.used;
  if (!e.used) json["reason"] = e.reason;
  json["pose"] = PoseJson(e.pose);
  json["sigma"] = PoseJson(e.sigma);
  json["mount"] = PoseJson(e.mount);
  json["mount_sigma"] = PoseJson(e.mount_sigma, e.unobservable);
  Json unobservable = Json::array();
  for (const PoseParameter q : e.unobservable) unobservable.push_back(PoseParameterName(q));
  json["unobservable"] = unobservable;
  json["state"] = TrackStateName(e.state);
  json["state_reason"] = e.state_reason;
  json["progress"] = Number(e.progress);
  json["frames_used"] = e.frames_used;
  json["change_chi2"] = Number(e.change_chi2);
  if (!e.warnings.empty()) json["warnings"] = e.warnings;
  json["latency_ms"] = Number(e.latency_ms);
  return json.dump(-1, ' ', false, Json::error_handler_t::replace);
}

}  // namespace groundcal
