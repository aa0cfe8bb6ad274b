// What a scenario observes in every frame, with the defaults of its situation filled in:
// which lines of each set, whether the vanishing points and the lateral are written, and where
// the ground points lie. Internal to the simulation layer; Scenario::Check and the simulation
// both read the scenario through it, so that they agree on the defaults.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "groundcal/closed_form.h"
#include "groundcal/simulator.h"

namespace groundcal::sim {

// Situations c and d observe exactly two lines per set (and write the lateral by default).
bool TwoLineSituation(Situation situation);
// The default of ObservationOptions::vanishing_point: on in situations a and c.
bool DefaultVanishingPoint(Situation situation);

// The indices of the observed lines of each set (none in situation e): those listed in
// observation.lines, otherwise all of the set's lines (a, b) or the two nearest the camera at
// rest (c, d).
std::vector<std::vector<int>> ObservedLines(const Scenario& scenario);

// Situation e's three Y values: observation.rectangle_y, or the first three offsets of the first
// line set (fewer when it has fewer; Scenario::Check refuses that).
std::vector<double> RectangleY(const Scenario& scenario);

struct ObservationPlan {
  std::vector<std::vector<int>> lines;  // ObservedLines
  bool vanishing_point = false;         // of every observed set (never in situation e)
  bool lateral_known = false;           // write Frame::lateral
  // The ground points, as (m ahead of the camera, Y): situation e's rectangle, then the markers.
  std::vector<Eigen::Vector2d> ground_places;
};

ObservationPlan PlanObservation(const Scenario& scenario);

}  // namespace groundcal::sim
