// The harnesses' shared checks (fuzz_common.h).
#include "fuzz_common.h"

#include <cxxabi.h>
#include <glog/logging.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <system_error>
#include <typeinfo>

#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"

namespace groundcal::fuzz {
namespace {

std::string Demangle(const char* name) {
  int status = 0;
  std::unique_ptr<char, void (*)(void*)> demangled(
      abi::__cxa_demangle(name, nullptr, nullptr, &status), std::free);
  return status == 0 && demangled ? demangled.get() : name;
}

void CheckFinite(double value, const std::string& where) {
  if (!std::isfinite(value)) {
    std::ostringstream message;
    message << where << " is " << value << " (not finite)";
    Fail(message.str());
  }
}

void CheckPose(const GroundPose& pose, const std::string& where) {
  CheckFinite(pose.yaw, where + ".yaw");
  CheckFinite(pose.pitch, where + ".pitch");
  CheckFinite(pose.roll, where + ".roll");
  CheckFinite(pose.height, where + ".height");
  CheckFinite(pose.lateral, where + ".lateral");
  if (pose.x) CheckFinite(*pose.x, where + ".x");
}

void CheckPair(const Eigen::Vector2d& pair, const std::string& where) {
  CheckFinite(pair.x(), where + "[0]");
  CheckFinite(pair.y(), where + "[1]");
}

// The process's own folder, removed at exit.
const std::filesystem::path& ScratchFolder() {
  namespace fs = std::filesystem;
  static const fs::path folder = [] {
    std::error_code error;
    fs::path base = "/dev/shm";
    if (!fs::is_directory(base, error) || access(base.c_str(), W_OK) != 0) {
      base = fs::temp_directory_path();
    }
    fs::path path = base / ("groundcal-fuzz-" + std::to_string(getpid()));
    fs::create_directories(path);
    std::atexit([] {
      std::error_code ignored;
      fs::remove_all(ScratchFolder(), ignored);
    });
    return path;
  }();
  return folder;
}

}  // namespace

void Fail(const std::string& what) {
  std::fprintf(stderr, "groundcal fuzz: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

void ExpectOnlyGroundcalErrors(const char* stage, const std::function<void()>& body) {
  try {
    body();
  } catch (const Error&) {
    // The one documented way for the library to refuse an input.
  } catch (const std::exception& e) {
    Fail(std::string(stage) + ": exception " + Demangle(typeid(e).name()) +
         " that is not a groundcal::Error: " + e.what());
  } catch (...) {
    const std::type_info* type = abi::__cxa_current_exception_type();
    Fail(std::string(stage) + ": exception of type " +
         (type != nullptr ? Demangle(type->name()) : std::string("?")) +
         " that is not a groundcal::Error");
  }
}

void CheckResultNumbers(const Result& result, const std::string& stage) {
  for (std::size_t k = 0; k < result.frames.size(); ++k) {
    const FrameResult& frame = result.frames[k];
    const std::string where = stage + ": frames[" + std::to_string(k) + "]";
    if (frame.ok) CheckPose(frame.pose, where + ".pose");
    if (frame.pose_closed_form) CheckPose(*frame.pose_closed_form, where + ".pose_closed_form");
    if (frame.sigma) CheckPose(*frame.sigma, where + ".sigma");
    if (frame.rms_px) CheckFinite(*frame.rms_px, where + ".rms_px");
  }
  if (result.mount) CheckPose(*result.mount, stage + ": mount");
  if (result.mount_sigma) {
    // A component held at its seed has a NaN sigma (not observed).
    GroundPose sigma = *result.mount_sigma;
    for (const std::string& key : result.mount_unobservable) {
      if (const auto p = FindPoseParameter(key)) Get(sigma, *p) = 0.0;
    }
    CheckPose(sigma, stage + ": mount.sigma");
  }
  if (result.intrinsics) {
    CheckFinite(result.intrinsics->fx, stage + ": intrinsics.fx");
    CheckFinite(result.intrinsics->fy, stage + ": intrinsics.fy");
    CheckFinite(result.intrinsics->cx, stage + ": intrinsics.cx");
    CheckFinite(result.intrinsics->cy, stage + ": intrinsics.cy");
  }
  for (const auto& [name, offsets] : result.line_offsets) {
    for (std::size_t k = 0; k < offsets.size(); ++k) {
      CheckFinite(offsets[k], stage + ": line_offsets." + name + "[" + std::to_string(k) + "]");
    }
  }
  CheckFinite(result.summary.seconds, stage + ": summary.seconds");
}

void CheckResultCounts(const Result& result, const std::string& stage) {
  int ok = 0;
  for (const FrameResult& frame : result.frames) ok += frame.ok ? 1 : 0;
  const int frames = static_cast<int>(result.frames.size());
  if (result.summary.frames != frames || result.summary.ok != ok ||
      result.summary.failed != frames - ok) {
    Fail(stage + ": summary says " + std::to_string(result.summary.frames) + " frames, " +
         std::to_string(result.summary.ok) + " ok, " + std::to_string(result.summary.failed) +
         " failed; the frames: " + std::to_string(frames) + ", " + std::to_string(ok) + " ok");
  }
}

void CheckDatasetNumbers(const Dataset& dataset, const std::string& stage) {
  const CameraIntrinsics& c = dataset.camera;
  CheckFinite(c.fx, stage + ": camera.fx");
  CheckFinite(c.fy, stage + ": camera.fy");
  CheckFinite(c.cx, stage + ": camera.cx");
  CheckFinite(c.cy, stage + ": camera.cy");
  for (double d : c.distortion) CheckFinite(d, stage + ": camera.distortion");
  CheckFinite(dataset.camera_x, stage + ": camera_position.x");
  for (const LineSet& set : dataset.line_sets) {
    CheckFinite(set.direction_deg, stage + ": line set " + set.name + " direction_deg");
    CheckFinite(set.offset_sigma, stage + ": line set " + set.name + " offset_sigma");
    for (double offset : set.offsets) CheckFinite(offset, stage + ": line set " + set.name);
  }
  for (std::size_t k = 0; k < dataset.frames.size(); ++k) {
    const Frame& frame = dataset.frames[k];
    const std::string where = stage + ": frames[" + std::to_string(k) + "]";
    if (frame.time) CheckFinite(*frame.time, where + ".time");
    if (frame.lateral) CheckFinite(*frame.lateral, where + ".lateral");
    for (const LineObservation& line : frame.lines) {
      for (const Eigen::Vector2d& p : line.points) CheckPair(p, where + ".lines.points");
    }
    for (const VanishingPointObservation& vp : frame.vanishing_points) {
      CheckPair(vp.point, where + ".vanishing_points");
    }
    for (const GroundPointObservation& g : frame.ground_points) {
      CheckPair(g.ground, where + ".ground_points.ground");
      CheckPair(g.pixel, where + ".ground_points.pixel");
    }
    if (frame.truth) CheckPose(*frame.truth, where + ".truth");
  }
  if (dataset.checkerboard) {
    CheckFinite(dataset.checkerboard->square, stage + ": checkerboard.square");
    CheckPair(dataset.checkerboard->board_origin_on_ground, stage + ": checkerboard.origin");
    for (const auto& view : dataset.checkerboard->views) {
      for (const Eigen::Vector2d& p : view) CheckPair(p, stage + ": checkerboard.views");
    }
  }
}

namespace {

// Write, read back, write again; the reader and writer are passed in so that one function
// serves results and datasets.
template <typename T, typename Write, typename Read>
std::string RoundTrip(const T& value, const std::string& stage, const char* what, Write write,
                      Read read) {
  std::ostringstream first;
  try {
    write(value, first);
  } catch (const std::exception& e) {
    Fail(stage + ": writing the " + what + " failed: " + e.what());
  }
  std::istringstream in(first.str());
  T again;
  try {
    again = read(in);
  } catch (const std::exception& e) {
    Fail(stage + ": the " + what + " that was written does not read back: " + e.what() +
         "\n--- written:\n" + first.str());
  }
  std::ostringstream second;
  try {
    write(again, second);
  } catch (const std::exception& e) {
    Fail(stage + ": writing the " + what + " read back failed: " + e.what());
  }
  if (first.str() != second.str()) {
    Fail(stage + ": the " + what + " read back is written differently\n--- first:\n" + first.str() +
         "\n--- second:\n" + second.str());
  }
  return first.str();
}

}  // namespace

std::string CheckResultRoundTrip(const Result& result, const std::string& stage) {
  return RoundTrip(
      result, stage, "result", [](const Result& r, std::ostream& out) { WriteResult(r, out); },
      [](std::istream& in) { return ReadResult(in, "written"); });
}

std::string CheckDatasetRoundTrip(const Dataset& dataset, const std::string& stage) {
  return RoundTrip(
      dataset, stage, "dataset", [](const Dataset& d, std::ostream& out) { WriteDataset(d, out); },
      [](std::istream& in) { return ReadDataset(in, "written"); });
}

std::string WriteScratchFile(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path path = ScratchFolder() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) Fail("cannot write " + path.string());
  return path.string();
}

void QuietLogging() {
  static bool done = false;
  if (done) return;
  done = true;
  google::InitGoogleLogging("groundcal_fuzz");
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = google::GLOG_FATAL;  // Ceres logs failed evaluations as errors
}

}  // namespace groundcal::fuzz
