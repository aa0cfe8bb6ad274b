// The names of the refinement's enums (one table each, enum_names.h), RefineOptions::Check and a
// calibration's defaults.
#include <algorithm>
#include <cmath>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "groundcal/enum_names.h"
#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/refine.h"

namespace groundcal {
namespace {

constexpr EnumName<RefineModel> kRefineModelNames[] = {{RefineModel::kPerFrame, "per_frame"},
                                                       {RefineModel::kMount, "mount"},
                                                       {RefineModel::kPerFrame, "per-frame"}};

constexpr EnumName<LossType> kLossTypeNames[] = {
    {LossType::kTrivial, "trivial"}, {LossType::kHuber, "huber"},
    {LossType::kCauchy, "cauchy"},   {LossType::kSoftL1, "soft_l1"},
    {LossType::kSoftL1, "soft-l1"},  {LossType::kSoftL1, "soft_l_one"}};

constexpr EnumName<LinearSolver> kLinearSolverNames[] = {
    {LinearSolver::kAuto, "auto"},
    {LinearSolver::kDenseSchur, "dense_schur"},
    {LinearSolver::kSparseSchur, "sparse_schur"},
    {LinearSolver::kIterativeSchur, "iterative_schur"},
    {LinearSolver::kSparseNormalCholesky, "sparse_normal_cholesky"},
    {LinearSolver::kDenseQr, "dense_qr"}};

}  // namespace

const char* RefineModelName(RefineModel model) { return NameOf(kRefineModelNames, model); }

RefineModel ParseRefineModel(const std::string& name) {
  return ParseName(kRefineModelNames, name, "model");
}

const char* LossTypeName(LossType loss) { return NameOf(kLossTypeNames, loss); }

LossType ParseLossType(const std::string& name) { return ParseName(kLossTypeNames, name, "loss"); }

const char* LinearSolverName(LinearSolver solver) { return NameOf(kLinearSolverNames, solver); }

LinearSolver ParseLinearSolver(const std::string& name) {
  return ParseName(kLinearSolverNames, name, "linear solver");
}

void RefineOptions::Check() const {
  const auto fail = [](const std::string& what) { throw InputError(what); };
  if (!(loss_scale > 0.0 && std::isfinite(loss_scale))) {
    fail("loss_scale: must be a positive number of pixels");
  }
  if (!(pixel_sigma >= 0.0 && std::isfinite(pixel_sigma))) {
    fail("pixel_sigma: must be >= 0 (0: estimate from the data)");
  }
  if (!(vanishing_point_sigma >= 0.0 && std::isfinite(vanishing_point_sigma))) {
    fail("vanishing_point_sigma: must be >= 0 (0: the pixel sigma)");
  }
  for (const PoseParameter p : kAllPoseParameters) {
    const double sigma = temporal_sigma[Index(p)];
    if (!(sigma >= 0.0 && std::isfinite(sigma))) {
      fail(std::string("temporal_sigma.") + PoseParameterName(p) + ": must be >= 0 (0: off)");
    }
  }
  const std::pair<const char*, double> body[5] = {{"body_pitch_sigma", body_pitch_sigma},
                                                  {"body_roll_sigma", body_roll_sigma},
                                                  {"body_heave_sigma", body_heave_sigma},
                                                  {"heading_sigma", heading_sigma},
                                                  {"lateral_sigma", lateral_sigma}};
  for (const auto& [name, value] : body) {
    if (!(value >= 0.0) || std::isnan(value)) {
      fail(std::string(name) + ": must be >= 0 (0: held at zero; infinity: no prior)");
    }
  }
  if (threads < 1) fail("threads: must be at least 1");
  if (max_iterations < 1) fail("max_iterations: must be at least 1");
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"function_tolerance", function_tolerance},
        {"gradient_tolerance", gradient_tolerance},
        {"parameter_tolerance", parameter_tolerance}}) {
    if (!(value >= 0.0 && value < 1.0)) fail(std::string(name) + ": must lie in [0, 1)");
  }
}

void RefineOptions::SetFreeIntrinsics(const std::vector<std::string>& names,
                                      const std::string& what) {
  free_fx = free_fy = free_cx = free_cy = false;
  for (const std::string& name : names) {
    if (name == "fx") {
      free_fx = true;
    } else if (name == "fy") {
      free_fy = true;
    } else if (name == "cx") {
      free_cx = true;
    } else if (name == "cy") {
      free_cy = true;
    } else if (!name.empty()) {
      throw InputError(what + ": '" + name + "' is not one of fx, fy, cx, cy");
    }
  }
}

RefineOptions CalibrationDefaults() {
  RefineOptions options;
  options.model = RefineModel::kMount;
  options.loss = LossType::kCauchy;
  options.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return options;
}

bool OffsetsMeasured(const Dataset& dataset) {
  return std::any_of(dataset.line_sets.begin(), dataset.line_sets.end(),
                     [](const LineSet& set) { return set.offset_sigma > 0.0; });
}

}  // namespace groundcal
