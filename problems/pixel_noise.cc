// The pixel noise: the sigma that whitens the pixel residuals (given, or seen in the closed-form
// solutions), and the a-posteriori sigma of the refined residuals that scales the covariance.
#include <algorithm>
#include <cmath>

#include "groundcal/error.h"
#include "groundcal/projection.h"
#include "line_residuals.h"
#include "refine_problem.h"

namespace groundcal::problems {
namespace {

// The pixel noise seen in the closed-form solutions: the RMS of the point-to-line distances, or
// with a robust loss their median absolute value / 0.6745 (outliers would inflate the RMS).
double SeedPixelSigma(const RefineProblem& p) {
  std::vector<double> r;
  for (const FrameState& f : p.frames) {
    if (!f.closed_form) continue;
    for (const LineSetView& view : f.views) {
      const Eigen::Vector3d u = GroundDirection(view.direction_deg);
      for (size_t k = 0; k < view.points.size(); ++k) {
        Eigen::Vector3d line;
        try {
          line = ImageOfGroundLine(p.dataset.camera.K(), f.closed_form->pose, u, view.offsets[k]);
        } catch (const DegenerateError&) {
          continue;  // seen at infinity by this pose (a set the closed form did not use)
        }
        for (const auto& px : view.points[k]) {
          r.push_back(std::abs(SignedDistanceToLine(line, px)));
        }
      }
    }
    for (const GroundPointObservation& g : f.points) {
      if (!f.seed) continue;
      const auto q = ProjectGroundPoint(p.dataset.camera.K(), f.seed->pose, g.ground);
      if (!q) continue;
      r.push_back(std::abs(q->x() - g.pixel.x()));
      r.push_back(std::abs(q->y() - g.pixel.y()));
    }
  }
  if (r.empty()) return 1.0;
  double sigma = 0.0;
  if (p.options.loss == LossType::kTrivial) {
    for (double v : r) sigma += v * v;
    sigma = std::sqrt(sigma / r.size());
  } else {
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    sigma = r[r.size() / 2] / 0.6745;
  }
  return std::max(sigma, 1e-6);
}

}  // namespace

void SetWhitening(RefineProblem* p) {
  // The given pixel sigma, or the closed form's residuals.
  if (p->options.pixel_sigma > 0.0) {
    p->sigma_px = p->options.pixel_sigma;
  } else {
    p->sigma_px = SeedPixelSigma(*p);
  }
  p->sigma_vp =
      p->options.vanishing_point_sigma > 0.0 ? p->options.vanishing_point_sigma : p->sigma_px;
}

std::vector<double> PixelResiduals(const RefineProblem& p, const FrameState& f) {
  std::vector<double> out;
  for (ceres::ResidualBlockId id : f.pixel_residuals) {
    const ceres::CostFunction* cost = p.problem->GetCostFunctionForResidualBlock(id);
    const auto* line = dynamic_cast<const ReweightedLine*>(cost);
    std::vector<double> values(line != nullptr ? line->points() : cost->num_residuals());
    if (line != nullptr) {
      std::vector<double*> blocks;
      p.problem->GetParameterBlocksForResidualBlock(id, &blocks);
      line->RawResiduals(blocks.data(), values.data());
    } else {
      p.problem->EvaluateResidualBlock(id, /*apply_loss_function=*/false, nullptr, values.data(),
                                       nullptr);
    }
    for (double v : values) out.push_back(v * p.sigma_px);
  }
  return out;
}

NoiseEstimate EstimateNoise(const RefineProblem& p, const ceres::Solver::Summary& summary) {
  NoiseEstimate noise;
  // Pixel residuals in pixels.
  // A frame that diverged to a non-finite pose must not make the noise (and so every sigma) NaN:
  // its residuals are left out (the frame itself is reported as diverged).
  std::vector<double> r;
  for (const FrameState& f : p.frames) {
    for (double v : PixelResiduals(p, f)) {
      if (std::isfinite(v)) r.push_back(v);
    }
  }
  if (r.empty()) return noise;
  double sigma = 0.0;
  if (p.options.loss == LossType::kTrivial) {
    double sum = 0.0;
    for (double v : r) sum += v * v;
    const double dof = std::max<double>(
        1.0, static_cast<double>(r.size()) - summary.num_effective_parameters_reduced);
    sigma = std::sqrt(sum / dof);
  } else {
    // Robust: the median absolute residual of a Gaussian is 0.6745 sigma.
    std::vector<double> a;
    for (double v : r) a.push_back(std::abs(v));
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    sigma = a[a.size() / 2] / 0.6745;
  }
  noise.a_posteriori_sigma = sigma;
  if (p.options.pixel_sigma == 0.0 && p.sigma_px > 0.0) {
    noise.covariance_scale = (sigma / p.sigma_px) * (sigma / p.sigma_px);
  }
  return noise;
}

}  // namespace groundcal::problems
