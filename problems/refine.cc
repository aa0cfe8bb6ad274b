// Refine(): the steps of refine_problem.h in order, like the short main() of Ceres' bundle
// adjuster: seed, whiten, build, solve, estimate the noise, the covariance, the result.
#include "groundcal/refine.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <string>

#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "refine_problem.h"

namespace groundcal {
namespace {

std::string Number(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

}  // namespace

namespace problems {

Result RefineWith(const Dataset& dataset, const std::vector<std::optional<GroundPose>>* initial,
                  const RefineOptions& options, const std::string& dataset_name,
                  CovarianceMethod method) {
  options.Check();
  dataset.Check(dataset_name.empty() ? "<dataset>" : dataset_name);
  if (HasTemporalPrior(options)) {
    for (const Frame& f : dataset.frames) {
      if (!f.time) {
        throw InputError("temporal_sigma needs frames[].time, and frame " + f.id + " has none");
      }
    }
  }
  const auto start = std::chrono::steady_clock::now();
  // Frames a detector refused are left out (WithoutRejectedFrames), with their seeds.
  Dataset storage;
  const Dataset& used = WithoutRejectedFrames(dataset, &storage);
  std::vector<std::optional<GroundPose>> used_initial;
  if (initial && &used != &dataset) {
    for (std::size_t k = 0; k < dataset.frames.size(); ++k)
      if (!dataset.frames[k].rejected) used_initial.push_back((*initial)[k]);
    initial = &used_initial;
  }
  if (used.frames.empty()) {
    Result result;
    result.dataset = dataset_name;
    result.method = "refined";
    return result;
  }
  RefineProblem problem(used, options);
  SeedFrames(initial, &problem);
  SetWhitening(&problem);
  BuildProblem(&problem);
  const ceres::Solver::Summary summary = SolveProblem(&problem);
  if (!problem.per_frame()) WarnOfTightPriors(problem);
  const NoiseEstimate noise = EstimateNoise(problem, summary);
  const Uncertainty uncertainty = ComputeUncertainty(problem, noise.covariance_scale, method);
  Result result = MakeResult(problem, noise, uncertainty, dataset_name);
  result.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace problems

Result Refine(const Dataset& dataset, const RefineOptions& options,
              const std::string& dataset_name) {
  return problems::RefineWith(dataset, nullptr, options, dataset_name,
                              problems::CovarianceMethod::kAuto);
}

Result Refine(const Dataset& dataset, const std::vector<std::optional<GroundPose>>& initial,
              const RefineOptions& options, const std::string& dataset_name) {
  if (initial.size() != dataset.frames.size()) {
    throw InputError("initial poses: " + std::to_string(initial.size()) + " given for " +
                     std::to_string(dataset.frames.size()) + " frames");
  }
  // A seed that is not a pose would reach Ceres, whose manifolds abort the process on NaN.
  for (size_t k = 0; k < initial.size(); ++k) {
    if (!initial[k]) continue;
    const std::string where = "initial poses[" + std::to_string(k) + "].";
    for (const PoseParameter p : kAllPoseParameters) {
      const double value = Get(*initial[k], p);
      if (!std::isfinite(value)) {
        throw InputError(where + PoseParameterName(p) + ": must be finite, got " + Number(value));
      }
    }
    if (initial[k]->x && !std::isfinite(*initial[k]->x)) {
      throw InputError(where + "x: must be finite, got " + Number(*initial[k]->x));
    }
    if (!(initial[k]->height > 0.0)) {
      throw InputError(where + "height: must be > 0 (the camera above the ground), got " +
                       Number(initial[k]->height));
    }
  }
  return problems::RefineWith(dataset, &initial, options, dataset_name,
                              problems::CovarianceMethod::kAuto);
}

}  // namespace groundcal
