// Seeding: each frame's views of its line sets (pixels undistorted), its offset blocks, its
// closed form and what starts its refinement; the seed of a frame that the closed form cannot
// solve (the nearest solved frame, with a temporal prior) and the mount model's seed.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "pose_models.h"
#include "refine_problem.h"

namespace groundcal::problems {
namespace {

bool SpansTwoDirections(const std::vector<LineSetView>& views) {
  for (size_t i = 0; i < views.size(); ++i) {
    for (size_t j = i + 1; j < views.size(); ++j) {
      const double d = (views[i].direction_deg - views[j].direction_deg) * kDegToRad;
      if (std::abs(std::sin(d)) > 0.1) return true;
    }
  }
  return false;
}

// The views of a frame's line sets and the offset block of each of their lines; a frame of
// ground points alone gets its points (per_frame) or the lines they lie on (mount).
void AddViews(RefineProblem* p, FrameState* f) {
  const Dataset& dataset = p->dataset;
  f->views = FrameLineSetViews(dataset, *f->frame);
  for (const LineSetView& view : f->views) {
    // Which dataset set is this view?
    size_t s = 0;
    while (dataset.line_sets[s].name != view.name) ++s;
    std::vector<double*> blocks;
    for (const LineObservation& obs : f->frame->lines) {
      if (obs.set == view.name) blocks.push_back(&p->set_shifts[s][p->line_groups[s][obs.index]]);
    }
    f->lines.push_back(blocks);
  }
  if (f->views.empty() && f->frame->ground_points.size() >= 6 && p->per_frame()) {
    f->points = f->frame->ground_points;
    std::vector<Eigen::Vector2d> raw;
    for (const GroundPointObservation& g : f->points) raw.push_back(g.pixel);
    const std::vector<Eigen::Vector2d> ideal = UndistortPixels(dataset.camera, raw);
    for (size_t k = 0; k < ideal.size(); ++k) f->points[k].pixel = ideal[k];
  } else if (f->views.empty() && f->frame->ground_points.size() >= 6) {
    try {
      LineSetView view = GroundPointLineView(dataset, *f->frame);
      const std::vector<double*> blocks(view.offsets.size(), &p->zero_shift);
      f->views.push_back(std::move(view));
      f->lines.push_back(blocks);
    } catch (const DegenerateError&) {
      // Reported below through the closed form's error.
    }
  }
}

// The closed form's geometry checks (CheckLineSetObservations) on each of the frame's line sets:
// a set that fails them is left out (with a warning), and a frame left without a set is not
// refined (its error says why), whatever could seed it: the mount, a temporal prior or a given
// pose would otherwise fit it to observations that cannot constrain it (a frame whose points
// all coincide came out "ok", 27 deg off with a sigma of 0.03 deg, and moved the mount). A set
// that is weak but not degenerate (a single line) stays: its sigma says how weak.
// Returns the frame's error when it is not refined for its geometry, else "".
std::string CheckGeometry(const Eigen::Matrix3d& K, const ClosedFormOptions& options,
                          FrameState* f) {
  if (f->views.empty()) return "";  // ground points refined as points: the closed form checks them
  std::vector<LineSetView> views;
  std::vector<std::vector<double*>> lines;
  std::vector<std::string> reasons;
  for (size_t v = 0; v < f->views.size(); ++v) {
    try {
      CheckLineSetObservations(K, f->views[v], options);
      views.push_back(std::move(f->views[v]));
      lines.push_back(std::move(f->lines[v]));
    } catch (const DegenerateError& e) {
      reasons.push_back("line set " + f->views[v].name + ": " + e.what());
    }
  }
  f->views = std::move(views);
  f->lines = std::move(lines);
  if (f->views.empty()) {
    std::string why;
    for (const std::string& r : reasons) why += (why.empty() ? "" : "; ") + r;
    return "frame " + f->frame->id + ": " + why +
           "; not refined: its observations cannot constrain its pose";
  }
  for (const std::string& r : reasons) f->warnings.push_back(r + "; not used");
  return "";
}

}  // namespace

void SeedFrames(const std::vector<std::optional<GroundPose>>* initial, RefineProblem* p) {
  const Dataset& dataset = p->dataset;
  const RefineOptions& options = p->options;
  p->frames.resize(dataset.frames.size());
  p->set_shifts.clear();
  p->line_groups.clear();
  for (const LineSet& set : dataset.line_sets) {
    p->line_groups.push_back(set.GroupOfLines());
    const std::vector<int>& g = p->line_groups.back();
    p->set_shifts.emplace_back(g.empty() ? 0 : *std::max_element(g.begin(), g.end()) + 1, 0.0);
  }
  for (size_t i = 0; i < p->frames.size(); ++i) {
    FrameState& f = p->frames[i];
    f.frame = &dataset.frames[i];
    AddViews(p, &f);
    // With a robust loss the data may hold gross outliers: keep them out of the seed.
    ClosedFormOptions closed_form;
    closed_form.reject_outliers = options.loss != LossType::kTrivial;
    closed_form.outlier_threshold = 3.0 * options.loss_scale;
    const std::string geometry_error = CheckGeometry(dataset.camera.K(), closed_form, &f);
    f.two_directions = SpansTwoDirections(f.views);
    f.x_observed = f.two_directions || !f.points.empty();
    try {
      f.closed_form = SolveFrame(dataset, *f.frame, closed_form);
      f.seed = f.closed_form;
    } catch (const DegenerateError& e) {
      f.error = e.what();
    }
    if (initial != nullptr && (*initial)[i]) {
      ClosedFormSolution given;
      given.pose = GroundFromCamera::FromPose(*(*initial)[i], dataset.camera_x);
      given.x_observed = (*initial)[i]->x.has_value();
      f.seed = given;
    }
    // A given pose without X, for points that observe it: the closed form's X (situation e's
    // closed form aligns the points along X).
    if (f.seed && !f.points.empty() && !f.seed->x_observed && f.closed_form &&
        f.closed_form->x_observed) {
      f.seed->pose.translation.x() = f.closed_form->pose.translation.x();
      f.seed->x_observed = true;
    }
    if (!geometry_error.empty()) {
      f.error = geometry_error;
      f.seed.reset();  // seeds neither the mount nor its neighbours
    } else if (f.views.empty() && f.points.empty()) {
      f.error = "frame " + f.frame->id + ": no line observations to refine";
    }
  }
}

std::vector<int> SeededFrames(const RefineProblem& p) {
  std::vector<int> seeded;
  for (size_t i = 0; i < p.frames.size(); ++i) {
    if (p.frames[i].seed) seeded.push_back(static_cast<int>(i));
  }
  return seeded;
}

const ClosedFormSolution* FrameSeed(const RefineProblem& p, size_t i,
                                    const std::vector<int>& seeded) {
  const FrameState& f = p.frames[i];
  if (f.seed) return &*f.seed;
  if (!HasTemporalPrior(p.options)) return nullptr;
  // The nearest frame that the closed form solved.
  int best = seeded.front();
  for (int s : seeded) {
    if (std::abs(s - static_cast<int>(i)) < std::abs(best - static_cast<int>(i))) best = s;
  }
  return &*p.frames[best].seed;
}

// The component-wise median of the seeds, which a few bad frames cannot move. Every body starts
// at rest: the body moves little, so the mount is a better start for a frame than its own closed
// form when that one is spoiled by outliers.
std::array<double, 5> MountSeed(const RefineProblem& p, const std::vector<int>& seeded) {
  std::array<std::vector<double>, 5> values;
  for (int s : seeded) {
    const GroundPose pose = p.frames[s].seed->Pose();
    for (const PoseParameter q : kAllPoseParameters) {
      const double v = Get(pose, q);
      values[MountIndex(q)].push_back(IsAngle(q) ? v * kDegToRad : v);
    }
  }
  std::array<double, 5> mount{};
  for (int k = 0; k < 5; ++k) {
    std::vector<double>& v = values[k];
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    mount[k] = v[v.size() / 2];
  }
  return mount;
}

}  // namespace groundcal::problems
