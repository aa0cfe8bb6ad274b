#include "observation_plan.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace groundcal::sim {

bool TwoLineSituation(Situation situation) {
  return situation == Situation::kC || situation == Situation::kD;
}

bool DefaultVanishingPoint(Situation situation) {
  return situation == Situation::kA || situation == Situation::kC;
}

std::vector<std::vector<int>> ObservedLines(const Scenario& s) {
  std::vector<std::vector<int>> lines(s.line_sets.size());
  if (s.observation.situation == Situation::kE) return lines;
  // The camera at rest, for "the two lines nearest the camera".
  const Eigen::Vector3d camera(s.mount.x, s.mount.lateral, s.mount.height);
  for (size_t i = 0; i < s.line_sets.size(); ++i) {
    const LineSet& set = s.line_sets[i];
    const auto listed = s.observation.lines.find(set.name);
    if (listed != s.observation.lines.end()) {
      lines[i] = listed->second;
      continue;
    }
    std::vector<int> all(set.offsets.size());
    for (size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
    if (TwoLineSituation(s.observation.situation)) {
      const double camera_offset = set.Normal().dot(camera);
      std::stable_sort(all.begin(), all.end(), [&](int a, int b) {
        return std::abs(set.offsets[a] - camera_offset) < std::abs(set.offsets[b] - camera_offset);
      });
      all.resize(std::min<size_t>(2, all.size()));
      std::sort(all.begin(), all.end());
    }
    lines[i] = all;
  }
  return lines;
}

std::vector<double> RectangleY(const Scenario& s) {
  if (!s.observation.rectangle_y.empty() || s.line_sets.empty()) return s.observation.rectangle_y;
  const std::vector<double>& offsets = s.line_sets.front().offsets;
  return std::vector<double>(offsets.begin(),
                             offsets.begin() + std::min<size_t>(3, offsets.size()));
}

ObservationPlan PlanObservation(const Scenario& scenario) {
  const ObservationOptions& o = scenario.observation;
  ObservationPlan plan;
  plan.lines = ObservedLines(scenario);
  plan.vanishing_point = o.situation != Situation::kE &&
                         o.vanishing_point.value_or(DefaultVanishingPoint(o.situation));
  // Situations c and d are the ones with a known lateral.
  plan.lateral_known = o.lateral_known.value_or(TwoLineSituation(o.situation));
  if (o.situation == Situation::kE) {
    for (double y : RectangleY(scenario)) {
      for (double ahead : o.rectangle_ahead) plan.ground_places.emplace_back(ahead, y);
    }
  }
  plan.ground_places.insert(plan.ground_places.end(), o.markers.begin(), o.markers.end());
  return plan;
}

}  // namespace groundcal::sim
