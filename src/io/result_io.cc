// Reading and writing result files (dataset-format.md, "Result").
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <utility>

#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/result.h"
#include "json_reader.h"

namespace groundcal {
namespace {

using internal::FiniteForWriting;
using internal::Json;
using internal::JsonCursor;
using internal::JsonPathIndex;
using internal::JsonPathKey;
using internal::ObjectReader;

constexpr char kResultFormat[] = "groundcal-result";
constexpr int kResultVersion = 1;

GroundPose ReadPose(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  GroundPose pose = internal::ReadGroundPose(object, /*positive_height=*/false);
  object.Finish();
  return pose;
}

// A sigma object (1 sigma values, deg and m; Result::Check wants them >= 0). A key in
// `unobservable` has no sigma: it is null, or absent (files of earlier versions), and reads as
// NaN ("not observed"); a number there, or null elsewhere in the mount's sigma, is refused (a
// frame's sigma has numbers only).
GroundPose ReadSigma(const JsonCursor& cursor, bool of_mount,
                     const std::vector<std::string>& unobservable = {}) {
  ObjectReader object(cursor);
  GroundPose sigma;
  for (const PoseParameter p : kAllPoseParameters) {
    const char* key = PoseParameterName(p);
    const bool held =
        std::find(unobservable.begin(), unobservable.end(), key) != unobservable.end();
    const std::optional<JsonCursor> value = object.Optional(key);
    if (held) {
      if (value && !value->json().is_null()) {
        value->Fail("is listed as unobservable, so it has no sigma (null, or no key)");
      }
      Get(sigma, p) = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    if (value && value->json().is_null() && of_mount) {
      value->Fail("null (not observed) is only for a number listed in mount.unobservable");
    }
    Get(sigma, p) = object.Required(key).AsNumber();
  }
  sigma.x = object.OptionalNumber("x");
  object.Finish();
  return sigma;
}

// A sigma as JSON: the keys of `unobservable` (their sigma NaN) null.
Json SigmaJson(GroundPose sigma, const std::string& path,
               const std::vector<std::string>& unobservable = {}) {
  for (const std::string& key : unobservable) {
    if (const std::optional<PoseParameter> p = FindPoseParameter(key)) Get(sigma, *p) = 0.0;
  }
  Json json = internal::GroundPoseToJson(sigma, path);
  for (const std::string& key : unobservable) json[key] = nullptr;
  return json;
}

FrameResult ReadFrameResult(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  FrameResult frame;
  frame.id = object.Required("id").AsString();
  const JsonCursor status = object.Required("status");
  const std::string status_text = status.AsString();
  if (status_text == "ok") {
    frame.ok = true;
    frame.pose = ReadPose(object.Required("pose"));
    if (object.Has("error")) object.FailAt("error", "allowed only when status is \"error\"");
  } else if (status_text == "error") {
    frame.ok = false;
    frame.error = object.Required("error").AsString();
    if (object.Has("pose")) object.FailAt("pose", "allowed only when status is \"ok\"");
  } else {
    status.Fail("expected \"ok\" or \"error\", got " + internal::DescribeJson(status.json()));
  }
  if (const auto pose = object.Optional("pose_closed_form"))
    frame.pose_closed_form = ReadPose(*pose);
  if (const auto sigma = object.Optional("sigma"))
    frame.sigma = ReadSigma(*sigma, /*of_mount=*/false);
  frame.rms_px = object.OptionalNumber("rms_px");
  frame.inliers = object.OptionalInt("inliers");
  if (const auto warnings = object.Optional("warnings")) {
    // An empty list is written as no list, so it cannot be read back.
    for (const JsonCursor& item : warnings->AsArray(1)) frame.warnings.push_back(item.AsString());
  }
  object.Finish();
  return frame;
}

ResultSummary ReadSummary(const JsonCursor& cursor) {
  ObjectReader object(cursor);
  ResultSummary summary;
  summary.frames = object.Required("frames").AsInt();
  summary.ok = object.Required("ok").AsInt();
  summary.failed = object.Required("failed").AsInt();
  summary.seconds = object.Required("seconds").AsNumber();
  object.Finish();
  return summary;
}

Json NumberJson(double value, const std::string& path) {
  return Json(FiniteForWriting(value, path));
}

Json FrameResultJson(const FrameResult& frame, const std::string& path) {
  Json json = Json::object();
  json["id"] = frame.id;
  json["status"] = frame.ok ? "ok" : "error";
  if (frame.ok) {
    json["pose"] = internal::GroundPoseToJson(frame.pose, JsonPathKey(path, "pose"));
  } else {
    json["error"] = frame.error;
  }
  if (frame.pose_closed_form) {
    json["pose_closed_form"] =
        internal::GroundPoseToJson(*frame.pose_closed_form, JsonPathKey(path, "pose_closed_form"));
  }
  if (frame.sigma) {
    json["sigma"] = SigmaJson(*frame.sigma, JsonPathKey(path, "sigma"));
  }
  if (frame.rms_px) json["rms_px"] = NumberJson(*frame.rms_px, JsonPathKey(path, "rms_px"));
  if (frame.inliers) json["inliers"] = *frame.inliers;
  if (!frame.warnings.empty()) json["warnings"] = frame.warnings;
  return json;
}

}  // namespace

Result ReadResult(std::istream& in, const std::string& source) {
  Json document = internal::ParseJson(in, source);
  const internal::ScopedJsonRelease release(document);
  ObjectReader root{JsonCursor(document, source)};
  internal::ReadFormatAndVersion(root, kResultFormat, kResultVersion);

  Result result;
  result.dataset = root.Required("dataset").AsString();
  result.method = root.Required("method").AsString();
  for (const JsonCursor& frame : root.Required("frames").AsArray()) {
    result.frames.push_back(ReadFrameResult(frame));
  }
  if (const auto mount = root.Optional("mount")) {
    ObjectReader mount_object(*mount);
    result.mount = internal::ReadGroundPose(mount_object, /*positive_height=*/false);
    if (const auto list = mount_object.Optional("unobservable")) {
      // An empty list is written as no list.
      for (const JsonCursor& item : list->AsArray(1)) {
        result.mount_unobservable.push_back(item.AsString());
      }
    }
    if (const auto sigma = mount_object.Optional("sigma")) {
      result.mount_sigma = ReadSigma(*sigma, /*of_mount=*/true, result.mount_unobservable);
    }
    mount_object.Finish();
  }
  if (const auto intrinsics = root.Optional("intrinsics")) {
    ObjectReader object(*intrinsics);
    Result::Intrinsics k;
    k.fx = object.Required("fx").AsNumber();
    k.fy = object.Required("fy").AsNumber();
    k.cx = object.Required("cx").AsNumber();
    k.cy = object.Required("cy").AsNumber();
    object.Finish();
    result.intrinsics = k;
  }
  if (const auto offsets = root.Optional("line_offsets")) {
    ObjectReader sets(*offsets);
    for (const auto& item : offsets->json().items()) {
      result.line_offsets.emplace_back(item.key(), sets.Required(item.key()).AsNumbers());
    }
    sets.Finish();
  }
  result.summary = ReadSummary(root.Required("summary"));
  root.Finish();
  result.Check(source);
  return result;
}

Result ReadResultFile(const std::string& path) {
  std::ifstream in = internal::OpenInputFile(path, "result");
  return ReadResult(in, path);
}

namespace {

// The result's document (WriteResult's); ResultWriter takes the members around its frames.
Json ResultJson(const Result& result) {
  Json root = Json::object();
  root["format"] = kResultFormat;
  root["version"] = kResultVersion;
  root["dataset"] = result.dataset;
  root["method"] = result.method;
  Json frames = Json::array();
  for (std::size_t k = 0; k < result.frames.size(); ++k) {
    frames.push_back(FrameResultJson(result.frames[k], JsonPathIndex("frames", k)));
  }
  root["frames"] = std::move(frames);
  if (result.mount) {
    Json mount = internal::GroundPoseToJson(*result.mount, "mount");
    if (!result.mount_unobservable.empty()) {
      Json list = Json::array();
      for (const std::string& key : result.mount_unobservable) list.push_back(key);
      mount["unobservable"] = std::move(list);
    }
    if (result.mount_sigma) {
      mount["sigma"] = SigmaJson(*result.mount_sigma, "mount.sigma", result.mount_unobservable);
    }
    root["mount"] = std::move(mount);
  } else if (result.mount_sigma) {
    throw Error("cannot write mount.sigma: the result has a mount_sigma but no mount");
  }
  if (result.intrinsics) {
    const Result::Intrinsics& k = *result.intrinsics;
    root["intrinsics"] = {{"fx", NumberJson(k.fx, "intrinsics.fx")},
                          {"fy", NumberJson(k.fy, "intrinsics.fy")},
                          {"cx", NumberJson(k.cx, "intrinsics.cx")},
                          {"cy", NumberJson(k.cy, "intrinsics.cy")}};
  }
  if (!result.line_offsets.empty()) {
    Json offsets = Json::object();
    for (const auto& [name, values] : result.line_offsets) {
      Json list = Json::array();
      for (size_t k = 0; k < values.size(); ++k) {
        list.push_back(
            NumberJson(values[k], "line_offsets." + name + "[" + std::to_string(k) + "]"));
      }
      offsets[name] = std::move(list);
    }
    root["line_offsets"] = std::move(offsets);
  }
  Json summary = Json::object();
  summary["frames"] = result.summary.frames;
  summary["ok"] = result.summary.ok;
  summary["failed"] = result.summary.failed;
  summary["seconds"] = NumberJson(result.summary.seconds, "summary.seconds");
  root["summary"] = std::move(summary);
  return root;
}

// The members of `root` before (`after` false) or after its frames.
Json MembersAround(const Json& root, bool after) {
  Json members = Json::object();
  bool past = false;
  for (const auto& item : root.items()) {
    if (item.key() == "frames") {
      past = true;
    } else if (past == after) {
      members[item.key()] = item.value();
    }
  }
  return members;
}

Json ResultHead(const std::string& dataset, const std::string& method) {
  Result head;
  head.dataset = dataset;
  head.method = method;
  return MembersAround(ResultJson(head), /*after=*/false);
}

}  // namespace

void WriteResult(const Result& result, std::ostream& out) {
  internal::WriteJson(ResultJson(result), out);
}

ResultWriter::ResultWriter(const std::string& dataset, const std::string& method, std::ostream& out)
    : out_(out),
      root_(std::make_unique<internal::StreamedJsonRoot>(ResultHead(dataset, method), "frames",
                                                         out)) {}

ResultWriter::~ResultWriter() = default;

void ResultWriter::Add(const FrameResult& frame) {
  if (finished_) throw Error("ResultWriter::Add after Finish");
  root_->Add(FrameResultJson(frame, JsonPathIndex("frames", count_)));
  ++count_;
  if (!out_) throw Error("cannot write JSON: the output stream failed");
}

void ResultWriter::Finish(const Result& rest) {
  if (finished_) throw Error("ResultWriter::Finish called twice");
  if (!rest.frames.empty()) throw Error("ResultWriter::Finish: give the frames to Add()");
  finished_ = true;
  root_->Finish(MembersAround(ResultJson(rest), /*after=*/true));
  if (!out_) throw Error("cannot write JSON: the output stream failed");
}

void WriteResultFile(const Result& result, const std::string& path) {
  std::ostringstream text;
  WriteResult(result, text);  // throws before the file is touched
  internal::WriteTextFile(path, text.str());
}

}  // namespace groundcal
