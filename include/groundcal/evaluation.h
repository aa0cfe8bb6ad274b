// A result joined to its dataset's truth: per frame and estimate the error of the five pose
// numbers and of ground points back-projected through the estimate (metrics.h), and the
// statistics of those errors per method and parameter with their CSV, Markdown and text tables.
// `groundcal evaluate` and `groundcal compare` print these; the benchmarks use the same rows.
#pragma once

#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "groundcal/dataset.h"
#include "groundcal/metrics.h"
#include "groundcal/pose.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/result.h"
#include "groundcal/tables.h"

namespace groundcal {

// The component of a pose error (deg or m).
double Get(const PoseError& error, PoseParameter parameter);

// One estimate of one frame against the frame's truth.
struct FrameEvaluation {
  std::string id;      // the frame's
  std::string method;  // the result's method, or closed_form for a refinement's seed
  bool ok = false;     // false: the method did not solve the frame, and nothing below is set
  GroundPose estimate, truth;
  PoseError error;  // estimate - truth
  // The ground points (GroundPointErrors: seen through the truth, back-projected through the
  // estimate), and over them: the RMS error and the farthest point's, m. Both NaN unless the
  // estimate brings every point back to the ground (a pitch error can put a far one beyond its
  // horizon); statistics leave NaN out.
  std::vector<GroundPointError> ground_points;
  double ground_rms = std::numeric_limits<double>::quiet_NaN();
  double ground_far = std::numeric_limits<double>::quiet_NaN();
  // The estimate has no X (its line sets run in one direction, or its model has none: the
  // dataset's camera_x stands for it) and the truth has one: the ground points are
  // back-projected from the truth's X, so that the ground error leaves out what the estimate
  // did not observe.
  bool x_not_observed = false;
};

// `estimate` against `truth` in a frame of `dataset` (its camera and camera_x); an estimate
// without x takes the truth's x for the ground points (x_not_observed).
FrameEvaluation EvaluatePose(const Dataset& dataset, const GroundPose& truth,
                             const GroundPose& estimate, const GroundPointOptions& ground = {});

struct Evaluation {
  // In the result's order; per solved frame of a refinement its closed-form seed first
  // (method closed_form), then the result's own pose. A frame the method did not solve has one
  // row, not ok, under the result's method.
  std::vector<FrameEvaluation> frames;
  int without_truth = 0;  // frames of the result whose dataset frame has no truth: no row
  // Ids of the result's frames that the dataset does not have (no truth to compare with: no
  // row), in the result's order.
  std::vector<std::string> not_in_dataset;
  int x_not_observed = 0;  // solved frames whose estimate has no X and whose truth has one
};

// Checks both first (Dataset::Check, Result::Check under RESULT_NAME: InputError as the readers
// give). A frame of the result that the dataset does not have is listed in not_in_dataset and
// left out.
Evaluation Evaluate(const Dataset& dataset, const Result& result,
                    const GroundPointOptions& ground = {},
                    const std::string& result_name = "<result>");

// The error statistics of one parameter of one method, over the frames it solved.
struct ParameterSummary {
  std::string method;
  std::string parameter;  // a PoseParameterName, ground (RMS per frame) or ground@far
  const char* unit = "";  // deg or m
  int digits = 4;         // decimals in tables: 4 (deg, and the ground), 5 (height, lateral)
  ErrorStats stats;
};

// Per method (in the order they first appear among solved rows), the five pose parameters,
// ground and ground@far.
std::vector<ParameterSummary> Summarize(const std::vector<FrameEvaluation>& frames);

// The summary as CSV: method,parameter,unit,frames,mean,rms,median,p95,max (10 significant
// digits).
void WriteSummaryCsv(const std::vector<ParameterSummary>& summary, std::ostream& out);
// The summary as a Markdown table: method, parameter, frames, mean, RMS, median, p95, max
// (each with its parameter's decimals).
MarkdownTable SummaryMarkdownTable(const std::vector<ParameterSummary>& summary);
// The summary as a fixed-width text table (a header line, then a line per parameter).
void WriteSummaryText(const std::vector<ParameterSummary>& summary, std::ostream& out);

}  // namespace groundcal
