// Refine(): the steps of refine_problem.h in order, like the short main() of Ceres' bundle
// adjuster: seed, whiten, build, solve, estimate the noise, the covariance, the result.
#include "groundcal/refine.h"

#include <chrono>

#include "groundcal/error.h"
#include "refine_problem.h"

namespace groundcal {
namespace problems {

Result RefineWith(const Dataset& dataset, const std::vector<std::optional<GroundPose>>* initial,
                  const RefineOptions& options, const std::string& dataset_name,
                  CovarianceMethod method) {
  options.Check();
  dataset.camera.Check();
  if (HasTemporalPrior(options)) {
    for (const Frame& f : dataset.frames) {
      if (!f.time) {
        throw InputError("temporal_sigma needs frames[].time, and frame " + f.id + " has none");
      }
    }
  }
  const auto start = std::chrono::steady_clock::now();
  RefineProblem problem(dataset, options);
  SeedFrames(initial, &problem);
  SetWhitening(&problem);
  BuildProblem(&problem);
  const ceres::Solver::Summary summary = SolveProblem(&problem);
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
  return problems::RefineWith(dataset, &initial, options, dataset_name,
                              problems::CovarianceMethod::kAuto);
}

}  // namespace groundcal
