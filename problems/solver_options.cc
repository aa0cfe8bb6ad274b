// The solver set-up (SetLinearSolver / SetOrdering of Ceres' bundle adjuster) and the solve.
#include <glog/logging.h>

#include <algorithm>
#include <limits>
#include <memory>

#include "groundcal/error.h"
#include "line_residuals.h"
#include "refine_problem.h"

namespace groundcal::problems {
namespace {

ceres::LinearSolverType CeresSolver(LinearSolver s) {
  switch (s) {
    case LinearSolver::kDenseSchur:
      return ceres::DENSE_SCHUR;
    case LinearSolver::kSparseSchur:
      return ceres::SPARSE_SCHUR;
    case LinearSolver::kIterativeSchur:
      return ceres::ITERATIVE_SCHUR;
    case LinearSolver::kSparseNormalCholesky:
      return ceres::SPARSE_NORMAL_CHOLESKY;
    case LinearSolver::kDenseQr:
      return ceres::DENSE_QR;
    case LinearSolver::kAuto:
      break;
  }
  return ceres::SPARSE_NORMAL_CHOLESKY;
}

void SetLinearSolver(const RefineProblem& p, ceres::Solver::Options* o) {
  const RefineOptions& options = p.options;
  if (options.linear_solver != LinearSolver::kAuto) {
    o->linear_solver_type = CeresSolver(options.linear_solver);
    return;
  }
  // Frames share the mount (or freed intrinsics / offsets) and, without temporal priors, are
  // otherwise independent: eliminate them (Schur). Otherwise the sparse normal equations.
  const bool shared = !p.per_frame() || options.free_fx || options.free_fy || options.free_cx ||
                      options.free_cy || options.estimate_offsets;
  o->linear_solver_type =
      shared && !HasTemporalPrior(options) ? ceres::DENSE_SCHUR : ceres::SPARSE_NORMAL_CHOLESKY;
}

// With a Schur solver, the mount model without temporal priors eliminates the body blocks and
// keeps the shared ones; otherwise Ceres finds its own ordering.
void SetOrdering(RefineProblem& p, ceres::Solver::Options* o) {
  if (o->linear_solver_type != ceres::DENSE_SCHUR && o->linear_solver_type != ceres::SPARSE_SCHUR &&
      o->linear_solver_type != ceres::ITERATIVE_SCHUR) {
    return;
  }
  if (p.per_frame() || HasTemporalPrior(p.options)) return;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (FrameState& f : p.frames) {
    if (f.in_problem) ordering->AddElementToGroup(f.body, 0);
  }
  ordering->AddElementToGroup(p.mount, 1);
  ordering->AddElementToGroup(p.intrinsics, 1);
  for (auto& shifts : p.set_shifts) {
    for (double& b : shifts) {
      if (p.problem->HasParameterBlock(&b)) ordering->AddElementToGroup(&b, 1);
    }
  }
  if (p.problem->HasParameterBlock(&p.zero_shift)) ordering->AddElementToGroup(&p.zero_shift, 1);
  o->linear_solver_ordering = ordering;
}

}  // namespace

bool HasTemporalPrior(const RefineOptions& options) {
  return std::any_of(options.temporal_sigma.begin(), options.temporal_sigma.end(),
                     [](double s) { return s > 0.0; });
}

ceres::Solver::Options SolverLimits(const RefineOptions& options) {
  ceres::Solver::Options o;
  o.max_num_iterations = options.max_iterations;
  o.function_tolerance = options.function_tolerance;
  o.gradient_tolerance = options.gradient_tolerance;
  o.parameter_tolerance = options.parameter_tolerance;
  o.num_threads = options.threads;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  return o;
}

ceres::Solver::Options SolverOptions(RefineProblem& p) {
  ceres::Solver::Options o = SolverLimits(p.options);
  SetLinearSolver(p, &o);
  SetOrdering(p, &o);
  return o;
}

namespace {

// Every line block's weights at the current values (LinePointsResidual); the lines' points'
// robust cost times two, and in `weighted` their squared norm under the weights replaced.
double Reweight(RefineProblem* p, double* weighted = nullptr) {
  double cost = 0.0;
  std::vector<double*> blocks;
  for (const auto& [id, line] : p->reweighted) {
    p->problem->GetParameterBlocksForResidualBlock(id, &blocks);
    cost += line->SetWeights(blocks.data(), p->loss.get(), weighted);
  }
  return cost;
}

}  // namespace

ceres::Solver::Summary SolveProblem(RefineProblem* p) {
  if (!p->AnyFrameInProblem()) return ceres::Solver::Summary();  // nothing to solve
  const ceres::Solver::Options o = SolverOptions(*p);
  std::string why;
  if (!o.IsValid(&why)) throw InputError("solver options: " + why);
  ceres::Solver::Summary summary;
  // The robust loss on the lines' points by iteratively reweighted least squares: weights from
  // the values, a solve, until the whole robust cost (the lines' points under the loss, and
  // every other block as Ceres sees it) stops falling; for a loss concave in r^2, as every loss
  // refine offers, each solve lowers a majoriser of it. The weights are left at the solution's,
  // where the covariance reads them.
  // Without a loss the weights stay 1 (as the blocks are made) and one solve is all.
  const bool reweighting = p->loss && !p->reweighted.empty();
  if (reweighting) Reweight(p);
  double previous = std::numeric_limits<double>::infinity();
  int solves = 0, iterations = 0;
  for (;;) {
    ceres::Solve(o, p->problem.get(), &summary);
    ++solves;
    iterations += static_cast<int>(summary.iterations.size());
    if (!summary.IsSolutionUsable() || !reweighting) break;
    double weighted = 0.0;
    const double robust = Reweight(p, &weighted);
    const double cost = summary.final_cost + 0.5 * (robust - weighted);
    const bool converged = !(previous - cost > o.function_tolerance * cost);
    previous = cost;
    if (converged || iterations >= o.max_num_iterations || solves >= kMaxReweightings) break;
  }
  VLOG(1) << summary.FullReport() << "\n"
          << solves << " reweighted solves, " << iterations << " iterations";
  if (VLOG_IS_ON(2)) {
    for (const auto& it : summary.iterations)
      VLOG(2) << it.iteration << " " << it.cost << " " << it.step_norm << " "
              << it.trust_region_radius << " " << it.step_is_successful;
  }
  if (!summary.IsSolutionUsable()) {
    throw DegenerateError("the refinement failed: " + summary.message);
  }
  return summary;
}

}  // namespace groundcal::problems
