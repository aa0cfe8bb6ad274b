// The covariance of the refined blocks (the Schur complement, or ceres::Covariance) and the
// 1-sigma of every frame's and the mount's five numbers it gives.
#include "covariance.h"

#include <glog/logging.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "drive_variance.h"
#include "groundcal/pose.h"
#include "pose_models.h"

namespace groundcal::problems {
namespace {

// The ambient-by-tangent Jacobian of a parameter block's manifold at its value (identity for
// a block without one): it maps a tangent-space covariance to the block's own numbers.
Eigen::MatrixXd AmbientFromTangent(const RefineProblem& p, const double* block, int size) {
  const ceres::Manifold* manifold = p.problem->GetManifold(block);
  if (manifold == nullptr) return Eigen::MatrixXd::Identity(size, size);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> j(manifold->AmbientSize(),
                                                                           manifold->TangentSize());
  manifold->PlusJacobian(block, j.data());
  return j;
}

// The five pose numbers (radians, m) and X of a rotation and centre.
Eigen::Matrix<double, 6, 1> PoseNumbers(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  const Eigen::Vector3d ypr = YawPitchRollFromRotation(r);
  Eigen::Matrix<double, 6, 1> v;
  v << ypr, t.z(), t.y(), t.x();
  return v;
}

// The sigma of one number from its variance, or none when the variance is not a finite number
// >= 0 (NaN from a non-finite Jacobian or scale; negative from the rounding of a covariance that
// is numerically singular in that number): `missing` then gets the number and its variance.
std::optional<double> SigmaOfVariance(double variance, const std::string& name, const char* unit,
                                      std::vector<std::string>* missing) {
  if (std::isfinite(variance) && variance >= 0.0) return std::sqrt(variance);
  char value[48];
  std::snprintf(value, sizeof value, "%.3g %s", variance, unit);
  missing->push_back(name + " (" + (std::isnan(variance) ? "not a number" : value) + ")");
  return std::nullopt;
}

// The reason for a sigma left out, from the numbers SigmaOfVariance could not take.
std::string MissingSigmaWarning(const std::string& what, const std::vector<std::string>& missing) {
  std::string list;
  for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
  return what + " not reported: the covariance gives no variance >= 0 for " + list;
}

void Singular(const char* why, std::string* error) {
  *error = std::string("the covariance is not available: ") + why +
           ", so some parameter is not observable from these data";
  LOG(WARNING) << *error;
}

// A symmetric block is invertible when, scaled to a unit diagonal by the diagonal of the
// information it came from (`reference`), its smallest eigenvalue is clear of rounding: a
// parameter that the others can imitate (intrinsics seen through one line set) leaves ~1e-12.
bool InvertSymmetric(const Eigen::MatrixXd& m, const Eigen::VectorXd& reference,
                     Eigen::MatrixXd* inverse) {
  const Eigen::VectorXd d = reference.cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled = d.asDiagonal() * m * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
  if (!(eig.eigenvalues().minCoeff() > 1e-9)) return false;
  *inverse = d.asDiagonal() * eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
             eig.eigenvectors().transpose() * d.asDiagonal();
  return true;
}

// The free shared blocks, the mount (when free) first: the columns the frames have in common.
std::vector<double*> FreeSharedBlocks(const RefineProblem& p) {
  std::vector<double*> shared;
  const auto add = [&](const double* b) {
    // Evaluate only reads the blocks; EvaluateOptions lists them as double*.
    if (p.problem->HasParameterBlock(b) && !p.problem->IsParameterBlockConstant(b)) {
      shared.push_back(const_cast<double*>(b));
    }
  };
  if (!p.per_frame()) add(p.mount);
  add(p.intrinsics);
  for (const auto& shifts : p.set_shifts) {
    for (const double& b : shifts) add(&b);
  }
  return shared;
}

// The frames' sigma from their joint covariance: the Jacobian of (yaw, pitch, roll, height,
// lateral) by the blocks, by numeric differences, and X where the frame observes it.
void PerFrameSigma(const RefineProblem& p, const JointCovariance& c, double scale, Uncertainty* u) {
  const double eps = 1e-7;
  const ceres::QuaternionManifold manifold;
  for (size_t i = 0; i < p.frames.size(); ++i) {
    const FrameState& f = p.frames[i];
    if (!f.in_problem) continue;
    Eigen::Matrix<double, 5, 6> J = Eigen::Matrix<double, 5, 6>::Zero();
    for (int k = 0; k < 3; ++k) {
      double delta[3] = {0, 0, 0}, plus[4], minus[4];
      delta[k] = eps;
      manifold.Plus(f.quaternion, delta, plus);
      delta[k] = -eps;
      manifold.Plus(f.quaternion, delta, minus);
      const Eigen::Vector3d t = Eigen::Map<const Eigen::Vector3d>(f.centre);
      Eigen::Matrix3d rp, rm;
      Eigen::Vector3d unused;
      PerFramePose()(plus, f.centre, &rp, &unused);
      PerFramePose()(minus, f.centre, &rm, &unused);
      const Eigen::Matrix<double, 6, 1> d = PoseNumbers(rp, t) - PoseNumbers(rm, t);
      J.col(k) = d.head<5>() / (2 * eps);
    }
    J(Index(PoseParameter::kHeight), 5) = 1.0;   // height = centre z
    J(Index(PoseParameter::kLateral), 4) = 1.0;  // lateral = centre y
    const Eigen::Matrix<double, 5, 5> cov = scale * J * c.frame_joint[i] * J.transpose();
    u->frame_sigma[i] = SigmaOf(cov, "sigma", &u->frame_warnings[i]);
    // X = centre x, where the frame observes it (held otherwise, with no variance); it is
    // optional, so it alone is left out when its variance is not usable.
    if (f.x_observed && u->frame_sigma[i]) {
      std::vector<std::string> missing;
      u->frame_sigma[i]->x = SigmaOfVariance(scale * c.frame_joint[i](3, 3), "x", "m^2", &missing);
      if (!missing.empty()) {
        u->frame_warnings[i] = MissingSigmaWarning("sigma of x", missing);
        LOG(WARNING) << u->frame_warnings[i];
      }
    }
  }
}

// The mount's sigma, and each frame's through the Jacobian of its pose by (mount, body).
// The indices of the frames in the problem, in time order (dataset order when a frame has no
// time).
std::vector<std::size_t> FramesInTimeOrder(const RefineProblem& p) {
  std::vector<std::size_t> frames;
  bool timed = true;
  for (std::size_t i = 0; i < p.frames.size(); ++i) {
    if (!p.frames[i].in_problem) continue;
    frames.push_back(i);
    timed = timed && p.frames[i].frame->time.has_value();
  }
  if (timed) {
    std::stable_sort(frames.begin(), frames.end(), [&](std::size_t a, std::size_t b) {
      return *p.frames[a].frame->time < *p.frames[b].frame->time;
    });
  }
  return frames;
}

// The mount's covariance from the drive itself (drive_variance.h), in the mount block's order:
// a sandwich clustered by frame. Linearised, the free shared blocks (mount, offsets, freed
// intrinsics) step from the truth by C_ff times the sum over frames of s_c, frame c's marginal
// gradient by those blocks (its body eliminated, SchurCovariance), plus the offsets' priors'.
// C_ff alone assumes every pixel residual independent with the refinement's sigma and
// every body motion independent with the prior's sigma. A road breaks both: its texture moves an
// edge the same way over many rows of a line and over consecutive frames, and a road wave takes
// many frames to pass. So the sum of the s_c gets its covariance from the frames' own series
// (CovarianceOfMean of n C_mf s_c, by its autocovariance in time); the offsets' priors, of no
// frame, keep theirs (their information). With the refined residuals s_c is the frame's marginal
// score (the body integrated out; for a linear mixed model Sigma^-1 (y - X m - Z b_hat) =
// V^-1 (y - X m)), so this is the cluster-robust (Liang-Zeger) covariance, with Newey-West
// weights across the frames.
// Not with a temporal prior (the frames are chained), fewer than kMinFramesForDriveVariance
// frames (the series says too little), a frame whose body is held whole, or a mount component
// held at its seed (no heading or lateral prior: the held seed's error reaches the others at
// second order, a yaw off by d turning into a roll of d sin(pitch), which neither covariance
// covers; C_ff with the prior's cruder but larger share is kept). False when it does not apply.
bool DriveCovariance(const RefineProblem& p, const JointCovariance& c,
                     Eigen::Matrix<double, 5, 5>* mount) {
  if (HasTemporalPrior(p.options)) return false;
  if (std::any_of(p.mount_held.begin(), p.mount_held.end(), [](bool held) { return held; })) {
    return false;
  }
  const std::vector<std::size_t> frames = FramesInTimeOrder(p);
  const int n = static_cast<int>(frames.size());
  if (n < kMinFramesForDriveVariance || c.mount_shared.rows() != 5) return false;
  std::vector<Eigen::VectorXd> steps(n);  // n C_mf s_c: their mean is the mount's step
  for (int t = 0; t < n; ++t) {
    const Eigen::VectorXd& score = c.frame_score[frames[t]];
    if (score.size() != c.mount_shared.cols()) return false;  // a body held whole
    steps[t] = n * (c.mount_shared * score);
  }
  *mount =
      CovarianceOfMean(steps) + c.mount_shared * c.unowned_information * c.mount_shared.transpose();
  return true;
}

void MountSigma(const RefineProblem& p, const JointCovariance& c, double scale, Uncertainty* u) {
  // The mount's covariance in PoseParameter order: row Index(q) is mount component MountIndex(q).
  Eigen::Matrix<double, 5, 5> order = Eigen::Matrix<double, 5, 5>::Zero();
  for (const PoseParameter q : kAllPoseParameters) order(Index(q), MountIndex(q)) = 1.0;
  std::array<bool, 5> held{};  // in PoseParameter order: the mount's unobservable components
  for (const PoseParameter q : kAllPoseParameters) held[Index(q)] = p.mount_held[MountIndex(q)];
  Eigen::Matrix<double, 5, 5> mount;  // the mount block's order
  if (DriveCovariance(p, c, &mount)) {
    VLOG(1) << "mount sigma (mount block's order) from the drive: "
            << mount.diagonal().cwiseSqrt().transpose()
            << "; the covariance's own: " << (scale * c.mount).diagonal().cwiseSqrt().transpose();
  } else {
    mount = scale * c.mount;
  }
  u->mount_sigma =
      SigmaOf(order * mount * order.transpose(), "mount sigma", &u->mount_warning, held);
  const MountPose model{p.dataset.camera_x};
  for (size_t i = 0; i < p.frames.size(); ++i) {
    const FrameState& f = p.frames[i];
    if (!f.in_problem) continue;
    const Eigen::Matrix<double, 5, 10> J = MountPoseJacobian(model, p.mount, f.body);
    const Eigen::Matrix<double, 5, 5> cov = scale * J * c.frame_joint[i] * J.transpose();
    u->frame_sigma[i] = SigmaOf(cov, "sigma", &u->frame_warnings[i]);
  }
}

}  // namespace

std::optional<GroundPose> SigmaOf(const Eigen::Matrix<double, 5, 5>& cov, const std::string& what,
                                  std::string* warning, const std::array<bool, 5>& held) {
  GroundPose s;
  std::vector<std::string> missing;
  for (const PoseParameter q : kAllPoseParameters) {
    if (held[Index(q)]) {  // not observed: its sigma is unknown, never 0
      Get(s, q) = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    const std::optional<double> sd = SigmaOfVariance(cov(Index(q), Index(q)), PoseParameterName(q),
                                                     IsAngle(q) ? "rad^2" : "m^2", &missing);
    if (sd) Get(s, q) = IsAngle(q) ? *sd * kRadToDeg : *sd;
  }
  if (!missing.empty()) {
    *warning = MissingSigmaWarning(what, missing);
    LOG(WARNING) << *warning;
    return std::nullopt;
  }
  return s;
}

Eigen::Matrix<double, 5, 10> MountPoseJacobian(const MountPose& model, const double* mount,
                                               const double* body) {
  const double eps = 1e-7;
  Eigen::Matrix<double, 5, 10> J;
  for (int k = 0; k < 10; ++k) {
    double m_plus[5], m_minus[5], b_plus[5], b_minus[5];
    std::copy(mount, mount + 5, m_plus);
    std::copy(mount, mount + 5, m_minus);
    std::copy(body, body + 5, b_plus);
    std::copy(body, body + 5, b_minus);
    (k < 5 ? m_plus[k] : b_plus[k - 5]) += eps;
    (k < 5 ? m_minus[k] : b_minus[k - 5]) -= eps;
    Eigen::Matrix3d rp, rm;
    Eigen::Vector3d tp, tm;
    model(m_plus, b_plus, &rp, &tp);
    model(m_minus, b_minus, &rm, &tm);
    J.col(k) = (PoseNumbers(rp, tp) - PoseNumbers(rm, tm)).head<5>() / (2 * eps);
  }
  return J;
}

// Covariance by the Schur complement, in time linear in the frames: the frames' blocks (the
// e-blocks) share residuals only with the shared blocks (the f-blocks: mount, freed
// intrinsics and offsets), never with each other, so with H = J^T J
//   S = H_ff - sum_i H_fe_i H_ee_i^-1 H_ef_i,   C_ff = S^-1,
//   C_ee_i = H_ee_i^-1 + H_ee_i^-1 H_ef_i C_ff H_fe_i H_ee_i^-1,   C_ef_i = -H_ee_i^-1 H_ef_i C_ff.
CovarianceStatus SchurCovariance(const RefineProblem& p, JointCovariance* covariance,
                                 std::string* error) {
  ceres::Problem& problem = *p.problem;
  // Evaluate only reads the blocks; EvaluateOptions lists them as double*.
  const auto mutable_block = [](const double* b) { return const_cast<double*>(b); };
  // Columns: the free shared blocks first, then each frame's free blocks.
  std::vector<double*> shared = FreeSharedBlocks(p);
  std::vector<double*> blocks = shared;
  std::vector<int> column_owner;  // -1: shared, else frame index
  std::vector<int> column_local;  // index within the shared columns or the frame's columns
  int shared_columns = 0;
  for (double* b : shared) {
    for (int k = 0; k < problem.ParameterBlockTangentSize(b); ++k) {
      column_owner.push_back(-1);
      column_local.push_back(shared_columns++);
    }
  }
  const size_t n = p.frames.size();
  std::vector<int> frame_columns(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const FrameState& f = p.frames[i];
    if (!f.in_problem) continue;
    const std::vector<const double*> own = p.per_frame()
                                               ? std::vector<const double*>{f.quaternion, f.centre}
                                               : std::vector<const double*>{f.body};
    for (const double* b : own) {
      if (problem.IsParameterBlockConstant(b)) continue;
      blocks.push_back(mutable_block(b));
      for (int k = 0; k < problem.ParameterBlockTangentSize(b); ++k) {
        column_owner.push_back(static_cast<int>(i));
        column_local.push_back(frame_columns[i]++);
      }
    }
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.apply_loss_function = true;
  eo.num_threads = p.options.threads;
  ceres::CRSMatrix jacobian;
  std::vector<double> residuals;
  if (!problem.Evaluate(eo, nullptr, &residuals, nullptr, &jacobian)) {
    return CovarianceStatus::kNotApplicable;
  }
  // Normal-equation blocks, and each frame's gradient (g_e by its blocks, g_f by the shared).
  const int F = shared_columns;
  Eigen::MatrixXd h_ff = Eigen::MatrixXd::Zero(F, F);
  Eigen::MatrixXd unowned = Eigen::MatrixXd::Zero(F, F);  // h_ff of the rows of no frame
  std::vector<Eigen::MatrixXd> h_ee(n), h_ef(n);
  std::vector<Eigen::VectorXd> g_e(n), g_f(n);
  for (size_t i = 0; i < n; ++i) {
    h_ee[i] = Eigen::MatrixXd::Zero(frame_columns[i], frame_columns[i]);
    h_ef[i] = Eigen::MatrixXd::Zero(frame_columns[i], F);
    g_e[i] = Eigen::VectorXd::Zero(frame_columns[i]);
    g_f[i] = Eigen::VectorXd::Zero(F);
  }
  for (int r = 0; r < jacobian.num_rows; ++r) {
    const int begin = jacobian.rows[r], end = jacobian.rows[r + 1];
    int frame = -1;
    for (int a = begin; a < end; ++a) {
      const int owner = column_owner[jacobian.cols[a]];
      if (owner < 0) continue;
      if (frame >= 0 && owner != frame) {
        return CovarianceStatus::kNotApplicable;  // a residual links two frames
      }
      frame = owner;
    }
    for (int a = begin; a < end; ++a) {
      const int ca = jacobian.cols[a];
      const double va = jacobian.values[a];
      if (frame >= 0) {
        (column_owner[ca] < 0 ? g_f[frame] : g_e[frame])[column_local[ca]] += va * residuals[r];
      }
      for (int b = begin; b < end; ++b) {
        const int cb = jacobian.cols[b];
        const double v = va * jacobian.values[b];
        const int oa = column_owner[ca], ob = column_owner[cb];
        if (oa < 0 && ob < 0) {
          h_ff(column_local[ca], column_local[cb]) += v;
          if (frame < 0) unowned(column_local[ca], column_local[cb]) += v;
        } else if (oa >= 0 && ob >= 0) {
          h_ee[oa](column_local[ca], column_local[cb]) += v;
        } else if (oa >= 0) {
          h_ef[oa](column_local[ca], column_local[cb]) += v;
        }
      }
    }
  }
  const auto singular = [error]() {
    Singular("the normal equations are singular", error);
    return CovarianceStatus::kSingular;
  };
  std::vector<Eigen::MatrixXd> h_ee_inv(n);
  Eigen::MatrixXd schur = h_ff;
  for (size_t i = 0; i < n; ++i) {
    if (frame_columns[i] == 0) continue;
    if (!InvertSymmetric(h_ee[i], h_ee[i].diagonal(), &h_ee_inv[i])) return singular();
    schur -= h_ef[i].transpose() * h_ee_inv[i] * h_ef[i];
  }
  Eigen::MatrixXd c_ff = Eigen::MatrixXd::Zero(F, F);
  if (F > 0 && !InvertSymmetric(schur, h_ff.diagonal(), &c_ff)) return singular();
  // Back to each block's own numbers.
  Eigen::MatrixXd mount_from_tangent;
  const int mount_offset = 0;  // the mount, when free, is the first shared block
  if (!p.per_frame()) {
    mount_from_tangent = Eigen::MatrixXd::Zero(5, 0);
    if (!shared.empty() && shared.front() == p.mount) {
      mount_from_tangent = AmbientFromTangent(p, p.mount, 5);
    }
    const int m = static_cast<int>(mount_from_tangent.cols());
    covariance->mount = mount_from_tangent * c_ff.block(mount_offset, mount_offset, m, m) *
                        mount_from_tangent.transpose();
    if (m > 0) {
      covariance->mount_shared = mount_from_tangent * c_ff.middleRows(mount_offset, m);
      covariance->unowned_information = unowned;
      // A frame's marginal gradient: g_f - H_fe H_ee^-1 g_e (exactly g_f at an exact optimum,
      // where g_e is zero; a solver's tolerance leaves g_e small but along the stiff directions
      // shared with the mount, which the elimination takes out).
      covariance->frame_score.assign(n, Eigen::VectorXd());
      for (size_t i = 0; i < n; ++i) {
        if (h_ee_inv[i].size() == 0) continue;
        covariance->frame_score[i] = g_f[i] - h_ef[i].transpose() * (h_ee_inv[i] * g_e[i]);
      }
    }
  }
  covariance->frame_joint.assign(n, Eigen::MatrixXd());
  for (size_t i = 0; i < n; ++i) {
    const FrameState& f = p.frames[i];
    if (!f.in_problem) continue;
    const Eigen::MatrixXd c_ee =
        h_ee_inv[i].size() > 0
            ? Eigen::MatrixXd(h_ee_inv[i] +
                              h_ee_inv[i] * h_ef[i] * c_ff * h_ef[i].transpose() * h_ee_inv[i])
            : Eigen::MatrixXd(0, 0);
    if (p.per_frame()) {
      // (rotation tangent 3, centre 3): the quaternion stays in its tangent space.
      Eigen::MatrixXd map = Eigen::MatrixXd::Zero(6, frame_columns[i]);
      map.topLeftCorner(3, 3).setIdentity();
      const Eigen::MatrixXd centre = AmbientFromTangent(p, f.centre, 3);
      map.bottomRightCorner(3, centre.cols()) = centre;
      covariance->frame_joint[i] = map * c_ee * map.transpose();
    } else {
      const Eigen::MatrixXd body = AmbientFromTangent(p, f.body, 5);
      const int m = static_cast<int>(mount_from_tangent.cols());
      Eigen::MatrixXd joint = Eigen::MatrixXd::Zero(10, 10);
      joint.topLeftCorner(5, 5) = covariance->mount;
      if (body.cols() > 0) {
        joint.bottomRightCorner(5, 5) = body * c_ee * body.transpose();
        if (m > 0) {
          const Eigen::MatrixXd c_ef = -h_ee_inv[i] * h_ef[i] * c_ff;  // body x shared
          const Eigen::MatrixXd cross = mount_from_tangent *
                                        c_ef.block(0, mount_offset, c_ef.rows(), m).transpose() *
                                        body.transpose();
          joint.topRightCorner(5, 5) = cross;
          joint.bottomLeftCorner(5, 5) = cross.transpose();
        }
      }
      covariance->frame_joint[i] = joint;
    }
  }
  return CovarianceStatus::kOk;
}

CovarianceStatus CeresCovariance(const RefineProblem& p, JointCovariance* covariance,
                                 std::string* error) {
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  co.num_threads = p.options.threads;
  co.apply_loss_function = true;
  ceres::Covariance ceres_covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks;
  for (const FrameState& f : p.frames) {
    if (!f.in_problem) continue;
    if (p.per_frame()) {
      blocks.emplace_back(f.quaternion, f.quaternion);
      blocks.emplace_back(f.centre, f.centre);
    } else {
      blocks.emplace_back(p.mount, f.body);
      blocks.emplace_back(f.body, f.body);
    }
  }
  if (!p.per_frame()) blocks.emplace_back(p.mount, p.mount);
  if (!ceres_covariance.Compute(blocks, p.problem.get())) {
    Singular("the Jacobian is rank deficient", error);
    return CovarianceStatus::kSingular;
  }
  covariance->frame_joint.assign(p.frames.size(), Eigen::MatrixXd());
  Eigen::Matrix<double, 5, 5, Eigen::RowMajor> mm = Eigen::Matrix<double, 5, 5>::Zero();
  if (!p.per_frame()) {
    ceres_covariance.GetCovarianceBlock(p.mount, p.mount, mm.data());
    covariance->mount = mm;
  }
  for (size_t i = 0; i < p.frames.size(); ++i) {
    const FrameState& f = p.frames[i];
    if (!f.in_problem) continue;
    if (p.per_frame()) {
      // The rotation-centre cross terms do not enter any sigma: left at zero.
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> qq, tt;
      ceres_covariance.GetCovarianceBlockInTangentSpace(f.quaternion, f.quaternion, qq.data());
      ceres_covariance.GetCovarianceBlock(f.centre, f.centre, tt.data());
      Eigen::MatrixXd joint = Eigen::MatrixXd::Zero(6, 6);
      joint.topLeftCorner(3, 3) = qq;
      joint.bottomRightCorner(3, 3) = tt;
      covariance->frame_joint[i] = joint;
    } else {
      Eigen::Matrix<double, 5, 5, Eigen::RowMajor> mb, bb;
      ceres_covariance.GetCovarianceBlock(p.mount, f.body, mb.data());
      ceres_covariance.GetCovarianceBlock(f.body, f.body, bb.data());
      Eigen::MatrixXd joint(10, 10);
      joint << Eigen::MatrixXd(mm), Eigen::MatrixXd(mb), Eigen::MatrixXd(mb).transpose(),
          Eigen::MatrixXd(bb);
      covariance->frame_joint[i] = joint;
    }
  }
  return CovarianceStatus::kOk;
}

Uncertainty ComputeUncertainty(const RefineProblem& p, double covariance_scale,
                               CovarianceMethod method) {
  Uncertainty u;
  u.frame_sigma.assign(p.frames.size(), std::nullopt);
  u.frame_warnings.assign(p.frames.size(), std::string());
  if (!p.options.covariance || !p.AnyFrameInProblem()) return u;
  JointCovariance c;
  CovarianceStatus status = CovarianceStatus::kNotApplicable;
  if (method == CovarianceMethod::kAuto) status = SchurCovariance(p, &c, &u.error);
  // Frames chained by temporal priors: Ceres' covariance of the whole problem.
  if (status == CovarianceStatus::kNotApplicable) status = CeresCovariance(p, &c, &u.error);
  if (status != CovarianceStatus::kOk) return u;
  if (p.per_frame()) {
    PerFrameSigma(p, c, covariance_scale, &u);
  } else {
    MountSigma(p, c, covariance_scale, &u);
  }
  return u;
}

}  // namespace groundcal::problems
