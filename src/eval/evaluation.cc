#include "groundcal/evaluation.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "../core/check_util.h"
#include "groundcal/error.h"

namespace groundcal {

double Get(const PoseError& error, PoseParameter parameter) {
  switch (parameter) {
    case PoseParameter::kYaw:
      return error.yaw;
    case PoseParameter::kPitch:
      return error.pitch;
    case PoseParameter::kRoll:
      return error.roll;
    case PoseParameter::kHeight:
      return error.height;
    case PoseParameter::kLateral:
      break;
  }
  return error.lateral;
}

FrameEvaluation EvaluatePose(const Dataset& dataset, const GroundPose& truth,
                             const GroundPose& estimate, const GroundPointOptions& ground) {
  FrameEvaluation row;
  row.ok = true;
  row.estimate = estimate;
  row.truth = truth;
  row.error = PoseDifference(estimate, truth);
  // X that the estimate does not have is not its error: the truth's stands for it.
  GroundPose seen = estimate;
  if (!estimate.x && truth.x) {
    seen.x = truth.x;
    row.x_not_observed = true;
  }
  row.ground_points = GroundPointErrors(dataset.camera.K(), truth, seen, dataset.camera_x, ground);
  double sum = 0.0;
  bool all = !row.ground_points.empty();
  for (const GroundPointError& p : row.ground_points) {
    all = all && p.ok;
    sum += p.error * p.error;
  }
  if (all) {
    row.ground_rms = std::sqrt(sum / row.ground_points.size());
    row.ground_far = row.ground_points.back().error;
  }
  return row;
}

Evaluation Evaluate(const Dataset& dataset, const Result& result, const GroundPointOptions& ground,
                    const std::string& result_name) {
  dataset.Check();
  result.Check(result_name);
  std::map<std::string, const Frame*> by_id;
  for (const Frame& f : dataset.frames) by_id[f.id] = &f;
  Evaluation out;
  for (const FrameResult& fr : result.frames) {
    const auto it = by_id.find(fr.id);
    if (it == by_id.end()) {
      out.not_in_dataset.push_back(fr.id);
      continue;
    }
    if (!it->second->truth) {
      ++out.without_truth;
      continue;
    }
    if (!fr.ok) {
      FrameEvaluation row;
      row.id = fr.id;
      row.method = result.method;
      out.frames.push_back(row);
      continue;
    }
    std::vector<std::pair<std::string, const GroundPose*>> estimates;
    if (fr.pose_closed_form) estimates.push_back({"closed_form", &*fr.pose_closed_form});
    estimates.push_back({result.method, &fr.pose});
    for (const auto& [method, pose] : estimates) {
      FrameEvaluation row = EvaluatePose(dataset, *it->second->truth, *pose, ground);
      row.id = fr.id;
      row.method = method;
      out.frames.push_back(std::move(row));
    }
    if (!fr.pose.x && it->second->truth->x) ++out.x_not_observed;
  }
  return out;
}

namespace {

// The parameters of a summary: the five pose numbers, then ground and ground@far.
constexpr int kSummaryParameters = kPoseParameterCount + 2;

double SummaryValue(const FrameEvaluation& row, int k) {
  if (k < kPoseParameterCount) return Get(row.error, kAllPoseParameters[k]);
  return k == kPoseParameterCount ? row.ground_rms : row.ground_far;
}

ParameterSummary SummaryOf(const std::string& method, int k) {
  ParameterSummary line;
  line.method = method;
  if (k < kPoseParameterCount) {
    const PoseParameter p = kAllPoseParameters[k];
    line.parameter = PoseParameterName(p);
    line.unit = PoseParameterUnit(p);
    line.digits = IsAngle(p) ? 4 : 5;
  } else {
    line.parameter = k == kPoseParameterCount ? "ground" : "ground@far";
    line.unit = "m";
    line.digits = 4;
  }
  return line;
}

}  // namespace

std::vector<ParameterSummary> Summarize(const std::vector<FrameEvaluation>& frames) {
  std::vector<std::string> methods;
  for (const FrameEvaluation& r : frames) {
    if (r.ok && std::find(methods.begin(), methods.end(), r.method) == methods.end()) {
      methods.push_back(r.method);
    }
  }
  std::vector<ParameterSummary> lines;
  for (const std::string& method : methods) {
    for (int k = 0; k < kSummaryParameters; ++k) {
      std::vector<double> v;
      for (const FrameEvaluation& r : frames) {
        if (r.ok && r.method == method && std::isfinite(SummaryValue(r, k))) {
          v.push_back(SummaryValue(r, k));
        }
      }
      ParameterSummary line = SummaryOf(method, k);
      line.stats = ComputeStats(v);
      lines.push_back(line);
    }
  }
  return lines;
}

void WriteSummaryCsv(const std::vector<ParameterSummary>& summary, std::ostream& out) {
  CsvWriter csv(out,
                {"method", "parameter", "unit", "frames", "mean", "rms", "median", "p95", "max"});
  for (const ParameterSummary& l : summary) {
    csv << l.method << l.parameter << l.unit << l.stats.count << l.stats.mean << l.stats.rms
        << l.stats.median << l.stats.p95 << l.stats.max;
    csv.EndRow();
  }
}

MarkdownTable SummaryMarkdownTable(const std::vector<ParameterSummary>& summary) {
  MarkdownTable table({"method", "parameter", "frames", "mean", "RMS", "median", "p95", "max"});
  for (const ParameterSummary& l : summary) {
    const ErrorStats& s = l.stats;
    table.AddRow({l.method, l.parameter, std::to_string(s.count), Fixed(s.mean, l.digits),
                  Fixed(s.rms, l.digits), Fixed(s.median, l.digits), Fixed(s.p95, l.digits),
                  Fixed(s.max, l.digits)});
  }
  return table;
}

void WriteSummaryText(const std::vector<ParameterSummary>& summary, std::ostream& out) {
  out << AlignLeft("method", 15) << AlignLeft("parameter", 11) << AlignRight("frames", 7);
  for (const char* column : {"mean", "rms", "median", "p95", "max"}) out << AlignRight(column, 12);
  out << '\n';
  for (const ParameterSummary& l : summary) {
    const ErrorStats& s = l.stats;
    out << AlignLeft(l.method, 15) << AlignLeft(l.parameter, 11)
        << AlignRight(std::to_string(s.count), 7);
    for (const double v : {s.mean, s.rms, s.median, s.p95, s.max}) {
      out << AlignRight(Fixed(v, l.digits), 12);
    }
    out << '\n';
  }
}

}  // namespace groundcal
