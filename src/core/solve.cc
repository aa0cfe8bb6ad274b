// Frame- and dataset-level closed form: picks the situation, undistorts, reports per frame.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "frame_loop.h"
#include "groundcal/camera.h"
#include "groundcal/closed_form.h"
#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/projection.h"
#include "groundcal/result.h"

namespace groundcal {
namespace {

// Keeps the two lines of a view with the widest offset spread (situations c and d).
LineSetView WidestPair(const LineSetView& view) {
  size_t lo = 0, hi = 0;
  for (size_t k = 0; k < view.offsets.size(); ++k) {
    if (view.offsets[k] < view.offsets[lo]) lo = k;
    if (view.offsets[k] > view.offsets[hi]) hi = k;
  }
  LineSetView out = view;
  out.offsets = {view.offsets[lo], view.offsets[hi]};
  out.points = {view.points[lo], view.points[hi]};
  return out;
}

int CountLinesWithPoints(const LineSetView& view, size_t min_points) {
  int n = 0;
  for (const auto& p : view.points) n += p.size() >= min_points ? 1 : 0;
  return n;
}

// Drops the lines with fewer than `min_points` points.
LineSetView KeepLinesWithPoints(const LineSetView& view, size_t min_points) {
  LineSetView out = view;
  out.offsets.clear();
  out.points.clear();
  for (size_t k = 0; k < view.points.size(); ++k) {
    if (view.points[k].size() >= min_points) {
      out.offsets.push_back(view.offsets[k]);
      out.points.push_back(view.points[k]);
    }
  }
  return out;
}

// The view a situation uses, or a reason why the view cannot serve it.
std::optional<LineSetView> ViewForSituation(const LineSetView& view, Situation situation,
                                            bool has_lateral, std::string* why) {
  const bool vp = view.vanishing_point.has_value();
  switch (situation) {
    case Situation::kA:
    case Situation::kC: {
      if (!vp) {
        *why = "situation " + std::string(SituationName(situation)) +
               " needs the set's vanishing point";
        return std::nullopt;
      }
      const size_t need = situation == Situation::kA ? 3 : 2;
      if (view.points.size() < need) {
        *why = "situation " + std::string(SituationName(situation)) + " needs " +
               std::to_string(need) + " lines, the set has " + std::to_string(view.points.size());
        return std::nullopt;
      }
      if (situation == Situation::kC) {
        if (!has_lateral) {
          *why = "situation c needs the frame's known lateral position";
          return std::nullopt;
        }
        return WidestPair(view);
      }
      return view;
    }
    case Situation::kB:
    case Situation::kD: {
      LineSetView out = KeepLinesWithPoints(view, 2);
      out.vanishing_point.reset();
      const size_t need = situation == Situation::kB ? 3 : 2;
      if (out.points.size() < need) {
        *why = "situation " + std::string(SituationName(situation)) + " needs " +
               std::to_string(need) + " lines of at least two points, the set has " +
               std::to_string(out.points.size());
        return std::nullopt;
      }
      if (situation == Situation::kD) {
        if (!has_lateral) {
          *why = "situation d needs the frame's known lateral position";
          return std::nullopt;
        }
        return WidestPair(out);
      }
      return out;
    }
    case Situation::kAuto: {
      if (vp && view.points.size() >= 3) return view;
      if (CountLinesWithPoints(view, 2) >= 3)
        return ViewForSituation(view, Situation::kB, false, why);
      if (has_lateral && vp && view.points.size() >= 2) return WidestPair(view);
      if (has_lateral && CountLinesWithPoints(view, 2) >= 2) {
        return ViewForSituation(view, Situation::kD, true, why);
      }
      *why = has_lateral ? "fewer than two usable lines"
                         : "fewer than three usable lines, and two lines need a known lateral "
                           "position";
      return std::nullopt;
    }
    case Situation::kE:
      break;
  }
  *why = "not a line situation";
  return std::nullopt;
}

ClosedFormSolution SolveGroundPoints(const Dataset& dataset, const Frame& frame,
                                     const ClosedFormOptions& options) {
  const LineSetView view = GroundPointLineView(dataset, frame);
  const Eigen::Matrix3d K = dataset.camera.K();
  ClosedFormSolution s = SolveLineSets(K, {view}, dataset.camera_x, std::nullopt, options);
  s.situation = Situation::kE;
  // The markers' known X fixes the camera's X too: shift it so that the back-projected markers
  // land, on average, on their known X.
  const std::vector<Eigen::Vector2d> pixels = [&] {
    std::vector<Eigen::Vector2d> raw;
    for (const auto& g : frame.ground_points) raw.push_back(g.pixel);
    return UndistortPixels(dataset.camera, raw);
  }();
  double shift = 0.0;
  int count = 0;
  for (size_t k = 0; k < pixels.size(); ++k) {
    const auto ground = BackProjectToGround(K, s.pose, pixels[k]);
    if (!ground) continue;
    shift += frame.ground_points[k].ground.x() - ground->x();
    ++count;
  }
  if (count > 0) {
    s.pose.translation.x() += shift / count;
    s.x_observed = true;
  }
  return s;
}

}  // namespace

std::vector<LineSetView> FrameLineSetViews(const Dataset& dataset, const Frame& frame,
                                           bool use_vanishing_points) {
  std::vector<LineSetView> views;
  for (const LineSet& set : dataset.line_sets) {
    LineSetView view;
    view.name = set.name;
    view.direction_deg = set.direction_deg;
    for (const LineObservation& line : frame.lines) {
      if (line.set != set.name) continue;
      view.offsets.push_back(set.offsets.at(line.index));
      view.points.push_back(UndistortPixels(dataset.camera, line.points));
    }
    if (use_vanishing_points) {
      for (const auto& vp : frame.vanishing_points) {
        if (vp.set == set.name) view.vanishing_point = UndistortPixel(dataset.camera, vp.point);
      }
    }
    if (!view.points.empty()) views.push_back(std::move(view));
  }
  return views;
}

LineSetView GroundPointLineView(const Dataset& dataset, const Frame& frame) {
  // Group the markers by Y (lines parallel to X), to 1 mm.
  std::map<long long, std::vector<size_t>> groups;
  for (size_t k = 0; k < frame.ground_points.size(); ++k) {
    groups[std::llround(frame.ground_points[k].ground.y() * 1000.0)].push_back(k);
  }
  LineSetView view;
  view.name = "ground_points";
  for (const auto& [key, members] : groups) {
    if (members.size() < 2) continue;
    std::vector<Eigen::Vector2d> raw;
    double y = 0.0;
    for (size_t k : members) {
      raw.push_back(frame.ground_points[k].pixel);
      y += frame.ground_points[k].ground.y();
    }
    view.offsets.push_back(y / members.size());
    view.points.push_back(UndistortPixels(dataset.camera, raw));
  }
  if (view.points.size() < 3) {
    throw DegenerateError(
        "situation e needs ground points on at least three lines parallel to X (equal Y), two "
        "points each; the frame has " +
        std::to_string(view.points.size()) + " such lines");
  }
  return view;
}

ClosedFormSolution SolveFrame(const Dataset& dataset, const Frame& frame,
                              const ClosedFormOptions& options) {
  const std::string where = "frame " + frame.id;
  try {
    if (options.situation == Situation::kE) return SolveGroundPoints(dataset, frame, options);
    const bool has_lateral = frame.lateral.has_value();
    std::vector<LineSetView> usable;
    std::string reasons;
    std::vector<std::string> unused;  // sets this situation cannot use, for the warnings
    for (const LineSetView& view : FrameLineSetViews(dataset, frame)) {
      std::string why;
      if (auto v = ViewForSituation(view, options.situation, has_lateral, &why)) {
        usable.push_back(std::move(*v));
      } else {
        reasons += (reasons.empty() ? "" : "; ") + ("line set " + view.name + ": " + why);
        unused.push_back("line set " + view.name + ": " + why + "; not used");
      }
    }
    // The sets left out before the solve come first in the solution's warnings.
    const auto with_unused = [&unused](ClosedFormSolution s) {
      s.warnings.insert(s.warnings.begin(), unused.begin(), unused.end());
      return s;
    };
    if (usable.empty()) {
      if (options.situation == Situation::kAuto && frame.ground_points.size() >= 6) {
        return with_unused(SolveGroundPoints(dataset, frame, options));
      }
      throw DegenerateError(reasons.empty() ? "no lines observed" : reasons);
    }
    // Name the set in the error of a single-set frame.
    if (usable.size() == 1) {
      try {
        return with_unused(
            SolveLineSets(dataset.camera.K(), usable, dataset.camera_x, frame.lateral, options));
      } catch (const DegenerateError& e) {
        throw DegenerateError("line set " + usable.front().name + ": " + e.what());
      }
    }
    return with_unused(
        SolveLineSets(dataset.camera.K(), usable, dataset.camera_x, frame.lateral, options));
  } catch (const DegenerateError& e) {
    throw DegenerateError(where + ": " + e.what());
  }
}

namespace {

// SolveDataset's solve of one frame.
void SolveInto(const Dataset& dataset, const Frame& frame, const ClosedFormOptions& options,
               FrameResult* fr) {
  const ClosedFormSolution s = SolveFrame(dataset, frame, options);
  fr->pose = s.Pose();
  fr->rms_px = s.rms_px;
  fr->warnings = s.warnings;
  if (!IsFinite(fr->pose) || !std::isfinite(s.rms_px)) {
    throw DegenerateError("frame " + frame.id + ": the solution is not finite");
  }
  const std::string implausible = ImplausiblePose(fr->pose);
  if (!implausible.empty()) {
    throw DegenerateError("frame " + frame.id + ": the solution is implausible (" + implausible +
                          ")");
  }
}

}  // namespace

FrameResult SolveFrameResult(const Dataset& dataset, const Frame& frame,
                             const ClosedFormOptions& options) {
  return internal::SolveOneFrame(
      frame, [&](const Frame& f, FrameResult* fr) { SolveInto(dataset, f, options, fr); });
}

Result SolveDataset(const Dataset& dataset, const ClosedFormOptions& options,
                    const std::string& dataset_name) {
  options.Check();
  dataset.Check(dataset_name.empty() ? "<dataset>" : dataset_name);
  Dataset storage;
  const Dataset& used = WithoutRejectedFrames(dataset, &storage);
  return internal::SolveEachFrame(
      used, "closed_form", dataset_name,
      [&](const Frame& frame, FrameResult* fr) { SolveInto(used, frame, options, fr); });
}

}  // namespace groundcal
