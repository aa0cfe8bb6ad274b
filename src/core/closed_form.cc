// The closed form of geometry.md, "Closed form".
//
// Notation: n_k is the image line of ground line k in normalised camera coordinates (unit
// length), d the ground direction u seen from the camera (the vanishing direction), (e1, e2) a
// basis of the plane orthogonal to d, and m_k = (n_k . e1, n_k . e2) / |.|. With r_w (the
// ground's w axis seen from the camera) = cos(g) e1 + sin(g) e2, every line satisfies
//
//     m_k ~ R(g) (-h, b - a_k) = R(g) A (a_k, 1)^T,   A = [[0, -h], [-1, b]],
//
// a projective map of the offset line onto the pencil of image lines through the vanishing
// point. Three lines fix the 2x2 matrix H = R(g) A up to scale (a direct linear transform;
// more lines give its least-squares estimate) and H gives g, h and b at once. For three lines
// this is exactly the paper's eq. (8) (RollTangentFromThreeLines, which the tests compare), and
// steps 4-5 of geometry.md are the decomposition of H.
#include "groundcal/closed_form.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

#include "check_util.h"
#include "groundcal/enum_names.h"
#include "groundcal/error.h"
#include "groundcal/line_fit.h"
#include "groundcal/projection.h"

namespace groundcal {
namespace {

Eigen::Matrix2d Rot2(double angle) {
  Eigen::Matrix2d r;
  r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  return r;
}

// One candidate of one line set: rotation, and the camera's coordinates along w and Z.
struct SetCandidate {
  Eigen::Matrix3d rotation;  // R_gc
  double height = 0.0;
  double along_w = 0.0;
};

// The result for one line set: the chosen candidate and how well it fits.
struct SetSolution {
  SetCandidate pose;
  Eigen::Vector3d u, w;
  double rms_px = 0.0;
  int points = 0;
  int lines = 0;
  double offset_span = 0.0;
  Situation situation = Situation::kAuto;
  std::vector<Eigen::Vector3d> normals;  // n_k, normalised camera coordinates
  std::vector<double> offsets;           // a_k
};

struct FittedLines {
  std::vector<Eigen::Vector3d> normals;  // unit n_k in normalised camera coordinates
  std::vector<Eigen::Vector3d> pixel_lines;
  std::optional<Eigen::Vector3d> direction;  // K^-1 v, when a vanishing point is given
};

// The image line of line k of a view (through the vanishing point when there is one); throws
// DegenerateError naming the line.
Eigen::Vector3d FitViewLine(const LineSetView& view, size_t k, const ClosedFormOptions& options) {
  try {
    const Eigen::Vector2d* anchor = view.vanishing_point ? &*view.vanishing_point : nullptr;
    if (options.reject_outliers) {
      return FitLineRejectingOutliers(view.points[k], anchor, options.outlier_threshold);
    }
    return anchor != nullptr ? FitLineThroughPoint(view.points[k], *anchor)
                             : FitLine(view.points[k]);
  } catch (const DegenerateError& e) {
    throw DegenerateError("line " + std::to_string(k) + " (offset " +
                          std::to_string(view.offsets[k]) + "): " + e.what());
  }
}

FittedLines FitLines(const Eigen::Matrix3d& K, const LineSetView& view,
                     const ClosedFormOptions& options) {
  FittedLines fitted;
  if (view.vanishing_point) {
    fitted.direction = (K.inverse() * view.vanishing_point->homogeneous()).normalized();
  }
  for (size_t k = 0; k < view.points.size(); ++k) {
    const Eigen::Vector3d line = FitViewLine(view, k, options);
    fitted.pixel_lines.push_back(line);
    fitted.normals.push_back((K.transpose() * line).normalized());
  }
  return fitted;
}

void CheckOffsets(const std::vector<double>& offsets, const ClosedFormOptions& options) {
  for (size_t i = 0; i < offsets.size(); ++i) {
    for (size_t j = i + 1; j < offsets.size(); ++j) {
      if (std::abs(offsets[i] - offsets[j]) < 1e-9) {
        throw DegenerateError("two lines have equal offsets (" +
                              internal::FormatDouble(offsets[i]) + " m and " +
                              internal::FormatDouble(offsets[j]) + " m)");
      }
    }
  }
  const auto [lo, hi] = std::minmax_element(offsets.begin(), offsets.end());
  if (*hi - *lo < options.min_offset_span) {
    throw DegenerateError("the offsets span " + internal::FormatDouble(*hi - *lo) +
                          " m, less than min_offset_span (" +
                          internal::FormatDouble(options.min_offset_span) + " m)");
  }
}

// The vanishing direction: the common point of the image lines (least squares), the
// eigenvector of sum n n^T with the smallest eigenvalue.
Eigen::Vector3d VanishingDirection(const std::vector<Eigen::Vector3d>& normals,
                                   const ClosedFormOptions& options) {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& n : normals) scatter += n * n.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  // Singular values of the stacked normals: s0 = sqrt(lambda2) >= s1 = sqrt(lambda1).
  if (!(std::sqrt(std::max(lambda[1], 0.0)) >
        options.min_normal_condition * std::sqrt(lambda[2]))) {
    throw DegenerateError(
        "the image lines coincide: all lines of the set are seen as one line, so they have no "
        "vanishing point");
  }
  return eig.eigenvectors().col(0);
}

// A unit e1 orthogonal to d, near the camera's x axis for a forward-looking camera
// (geometry.md step 2: e1 ~ d x (0, 1, 0)).
Eigen::Vector3d BasisE1(const Eigen::Vector3d& d) {
  Eigen::Vector3d e1 = d.cross(Eigen::Vector3d::UnitY());
  if (e1.norm() < 1e-3) e1 = d.cross(Eigen::Vector3d::UnitX());
  return e1.normalized();
}

std::vector<Eigen::Vector2d> PencilCoordinates(const std::vector<Eigen::Vector3d>& normals,
                                               const Eigen::Vector3d& e1,
                                               const Eigen::Vector3d& e2) {
  std::vector<Eigen::Vector2d> m;
  for (const auto& n : normals) {
    Eigen::Vector2d v(n.dot(e1), n.dot(e2));
    const double norm = v.norm();
    if (!(norm > 1e-12)) {
      throw DegenerateError("an image line does not pass near the vanishing point");
    }
    m.push_back(v / norm);
  }
  return m;
}

// Offsets normalised (Hartley) for the projective map: a = mean + scale * a'.
struct OffsetFrame {
  double mean = 0.0;
  double scale = 1.0;
};

OffsetFrame NormaliseOffsets(const std::vector<double>& a) {
  OffsetFrame f;
  for (double v : a) f.mean += v;
  f.mean /= a.size();
  double ss = 0.0;
  for (double v : a) ss += (v - f.mean) * (v - f.mean);
  f.scale = std::sqrt(ss / a.size());
  return f;
}

// The 2x2 projective map H = R(g) [[0, -h], [-1, b]] (in normalised offsets) as the null
// vector (H11, H12, H21, H22) of the lines' conditions m x (H (a', 1)) = 0, one row each:
// m1 (H21 a' + H22) - m2 (H11 a' + H12) = 0. Three lines: the exact null vector from the 3x3
// minors; more: the least-squares one.
Eigen::Vector4d ProjectiveMapNullVector(const std::vector<Eigen::Vector2d>& m,
                                        const std::vector<double>& a, const OffsetFrame& frame) {
  const auto row = [&](size_t k) {
    const double ak = (a[k] - frame.mean) / frame.scale;
    return Eigen::RowVector4d(-m[k].y() * ak, -m[k].y(), m[k].x() * ak, m[k].x());
  };
  if (a.size() == 3) {
    Eigen::Matrix<double, 3, 4> rows;
    for (int k = 0; k < 3; ++k) rows.row(k) = row(k);
    Eigen::Vector4d v;
    for (int j = 0; j < 4; ++j) {
      Eigen::Matrix3d minor;
      for (int c = 0, cc = 0; c < 4; ++c) {
        if (c != j) minor.col(cc++) = rows.col(c);
      }
      v[j] = (j % 2 == 0 ? 1.0 : -1.0) * minor.determinant();
    }
    if (v.norm() > 0.0) return v.normalized();
  }
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  for (size_t k = 0; k < a.size(); ++k) {
    const Eigen::RowVector4d r = row(k);
    normal += r.transpose() * r;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(normal);
  return eig.eigenvectors().col(0);
}

// (g, h, b) from the projective map's null vector: column 0 of H is s R(g) (0, -1) =
// s (sin g, -cos g), column 1 is s R(g) (-h, b). g + pi is the 180-degree twin with the same
// h and b.
bool DecomposeProjectiveMap(const Eigen::Vector4d& v, const OffsetFrame& frame, double* gamma,
                            double* h, double* b) {
  Eigen::Matrix2d h_norm;
  h_norm << v[0], v[1], v[2], v[3];
  Eigen::Matrix2d s_inv;
  s_inv << 1.0 / frame.scale, -frame.mean / frame.scale, 0.0, 1.0;
  const Eigen::Matrix2d hm = h_norm * s_inv;
  const double s = hm.col(0).norm();
  if (!(s > 1e-12 * hm.norm())) return false;
  *gamma = std::atan2(hm(0, 0), -hm(1, 0));
  const Eigen::Vector2d hb = Rot2(-*gamma) * hm.col(1) / s;
  *h = -hb.x();
  *b = hb.y();
  return true;
}

// (g, h) candidates for two lines with the lateral position known (situations c, d): the
// condition that both lines give one height is a homogeneous quadratic in (cos g, sin g).
std::vector<std::pair<double, double>> SolveTwoLines(const std::vector<Eigen::Vector2d>& m,
                                                     const std::vector<double>& a, double b) {
  const double b1 = b - a[0], b2 = b - a[1];
  const Eigen::Vector2d& m1 = m[0];
  const Eigen::Vector2d& m2 = m[1];
  // Per line: h (my c - mx s) + (b - a_k)(mx c + my s) = 0.
  const double qcc = b1 * m1.x() * m2.y() - b2 * m2.x() * m1.y();
  const double qcs = (b1 - b2) * (m1.y() * m2.y() - m1.x() * m2.x());
  const double qss = -b1 * m1.y() * m2.x() + b2 * m2.y() * m1.x();
  std::vector<double> gammas;
  const double disc = qcs * qcs - 4.0 * qcc * qss;
  const double scale = std::abs(qcc) + std::abs(qcs) + std::abs(qss);
  if (!(scale > 0.0) || disc < -1e-12 * scale * scale) return {};
  const double root = std::sqrt(std::max(disc, 0.0));
  // Solve in t = tan g (leading coefficient qss) or in u = cot g (leading qcc), whichever is
  // better conditioned, with the cancellation-free form of the roots.
  const bool in_tan = std::abs(qss) >= std::abs(qcc);
  const double qa = in_tan ? qss : qcc, qc = in_tan ? qcc : qss;
  const double q = -0.5 * (qcs + (qcs >= 0.0 ? root : -root));
  std::vector<double> roots;
  if (q != 0.0) roots.push_back(qc / q);
  if (qa != 0.0) roots.push_back(q / qa);
  for (double r : roots) gammas.push_back(in_tan ? std::atan(r) : std::atan2(1.0, r));
  std::vector<std::pair<double, double>> out;
  for (double g : gammas) {
    const double c = std::cos(g), s = std::sin(g);
    // Least-squares h from both lines.
    double num = 0.0, den = 0.0;
    for (int k = 0; k < 2; ++k) {
      const double qk = m[k].y() * c - m[k].x() * s;
      const double pk = m[k].x() * c + m[k].y() * s;
      num += -(b - a[k]) * pk * qk;
      den += qk * qk;
    }
    if (den > 0.0) out.emplace_back(g, num / den);
  }
  return out;
}

double RmsResidual(const Eigen::Matrix3d& K, const SetCandidate& c, const Eigen::Vector3d& u,
                   const Eigen::Vector3d& w, const LineSetView& view, int* points) {
  const double intrinsics[4] = {K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
  const Eigen::Vector3d t = c.along_w * w + c.height * Eigen::Vector3d::UnitZ();
  double sum = 0.0;
  int count = 0;
  for (size_t k = 0; k < view.points.size(); ++k) {
    const Eigen::Vector3d line = GroundLineImage(c.rotation, t, u, view.offsets[k], intrinsics);
    const double norm = line.head<2>().norm();
    for (const auto& p : view.points[k]) {
      const double r = line.dot(p.homogeneous()) / norm;
      sum += r * r;
      ++count;
    }
  }
  if (points != nullptr) *points = count;
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

// Fraction of the observed pixels whose rays go down to the ground (cheirality).
double DownwardFraction(const Eigen::Matrix3d& k_inv, const Eigen::Matrix3d& rotation,
                        const LineSetView& view) {
  int down = 0, count = 0;
  for (const auto& line : view.points) {
    for (const auto& p : line) {
      if ((rotation * k_inv * p.homogeneous()).z() < 0.0) ++down;
      ++count;
    }
  }
  return count > 0 ? static_cast<double>(down) / count : 0.0;
}

SetSolution SolveOneSet(const Eigen::Matrix3d& K, const LineSetView& view,
                        std::optional<double> known_along_w, const ClosedFormOptions& options) {
  const int n = static_cast<int>(view.points.size());
  if (view.offsets.size() != view.points.size()) {
    throw Error("LineSetView: offsets and points differ in size");
  }
  if (n < 2) {
    throw DegenerateError("fewer than two lines (" + std::to_string(n) + ")");
  }
  if (n == 2 && !known_along_w) {
    throw DegenerateError("two lines need a known lateral position (frames[].lateral)");
  }
  CheckOffsets(view.offsets, options);
  const FittedLines fitted = FitLines(K, view, options);

  // Step 1: the vanishing direction (its sign is tried both ways below).
  Eigen::Vector3d d;
  if (fitted.direction) {
    d = *fitted.direction;
  } else if (n == 2) {
    d = fitted.normals[0].cross(fitted.normals[1]);
    if (!(d.norm() > options.min_normal_condition)) {
      throw DegenerateError("the two image lines coincide: no vanishing point");
    }
    d.normalize();
  } else {
    d = VanishingDirection(fitted.normals, options);
  }

  SetSolution best;
  best.u = GroundDirection(view.direction_deg);
  best.w = Eigen::Vector3d::UnitZ().cross(best.u);
  Eigen::Matrix3d ground_axes;  // [u w Z]
  ground_axes << best.u, best.w, Eigen::Vector3d::UnitZ();

  bool found = false;
  double best_rms = std::numeric_limits<double>::infinity();
  double best_fraction = -1.0;
  int candidates_with_height = 0;
  // Step 2: the basis around d. For -d the basis is (-e1, e2), which negates the first
  // pencil coordinate and, in the projective map, the H21 and H22 entries of its null vector.
  const Eigen::Vector3d e1_plus = BasisE1(d);
  const Eigen::Vector3d e2 = d.cross(e1_plus);
  const std::vector<Eigen::Vector2d> m_plus = PencilCoordinates(fitted.normals, e1_plus, e2);
  OffsetFrame offset_frame;
  Eigen::Vector4d null_plus = Eigen::Vector4d::Zero();
  if (n >= 3) {
    offset_frame = NormaliseOffsets(view.offsets);
    null_plus = ProjectiveMapNullVector(m_plus, view.offsets, offset_frame);
  }
  const Eigen::Matrix3d k_inv = K.inverse();
  for (double sign : {1.0, -1.0}) {
    const Eigen::Vector3d ds = sign * d;
    const Eigen::Vector3d e1 = sign * e1_plus;
    std::vector<Eigen::Vector2d> m = m_plus;
    if (sign < 0) {
      for (auto& v : m) v.x() = -v.x();
    }
    // Steps 3-4: roll about d, height and lateral.
    std::vector<std::pair<double, std::pair<double, double>>> solutions;  // g, (h, b)
    if (n >= 3) {
      double g, h, b;
      const Eigen::Vector4d null =
          sign > 0 ? null_plus
                   : Eigen::Vector4d(null_plus[0], null_plus[1], -null_plus[2], -null_plus[3]);
      if (DecomposeProjectiveMap(null, offset_frame, &g, &h, &b)) {
        solutions.push_back({g, {h, b}});
      }
    } else {
      for (const auto& [g, h] : SolveTwoLines(m, view.offsets, *known_along_w)) {
        solutions.push_back({g, {h, *known_along_w}});
      }
    }
    for (const auto& [g0, hb] : solutions) {
      if (!(hb.first > 0.0) || !std::isfinite(hb.first) || !std::isfinite(hb.second)) continue;
      ++candidates_with_height;
      for (double g : {g0, g0 + kPi}) {
        // Step 5: the rotation. R_gc^T [u w Z] = [d r_w r_Z].
        const Eigen::Vector3d r_w = std::cos(g) * e1 + std::sin(g) * e2;
        const Eigen::Vector3d r_z = ds.cross(r_w);
        Eigen::Matrix3d seen;  // [d r_w r_Z]
        seen << ds, r_w, r_z;
        SetCandidate c;
        c.rotation = ground_axes * seen.transpose();
        c.height = hb.first;
        c.along_w = hb.second;
        // Step 6: cheirality, then the best fit.
        const double fraction = DownwardFraction(k_inv, c.rotation, view);
        if (fraction < options.min_cheirality_fraction) continue;
        int points = 0;
        const double rms = RmsResidual(K, c, best.u, best.w, view, &points);
        const bool better = !found || fraction > best_fraction + 0.25 ||
                            (fraction > best_fraction - 0.25 && rms < best_rms);
        if (better) {
          found = true;
          best_rms = rms;
          best_fraction = fraction;
          best.pose = c;
          best.points = points;
        }
      }
    }
  }
  if (!found) {
    if (candidates_with_height == 0) {
      throw DegenerateError("no candidate pose puts the camera above the ground (h > 0)");
    }
    throw DegenerateError(
        "no candidate pose sees the observed points on the ground (cheirality test failed)");
  }
  best.rms_px = best_rms;
  best.lines = n;
  const auto [lo, hi] = std::minmax_element(view.offsets.begin(), view.offsets.end());
  best.offset_span = *hi - *lo;
  best.normals = fitted.normals;
  best.offsets = view.offsets;
  if (n >= 3) {
    best.situation = view.vanishing_point ? Situation::kA : Situation::kB;
  } else {
    best.situation = view.vanishing_point ? Situation::kC : Situation::kD;
  }
  return best;
}

// The rotation nearest (Frobenius) to a weighted sum of rotations: their chordal mean.
Eigen::Matrix3d ChordalMean(const std::vector<Eigen::Matrix3d>& rotations,
                            const std::vector<double>& weights) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < rotations.size(); ++i) sum += weights[i] * rotations[i];
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

bool DirectionsSpanPlane(const std::vector<SetSolution>& sets) {
  for (size_t i = 0; i < sets.size(); ++i) {
    for (size_t j = i + 1; j < sets.size(); ++j) {
      if (std::abs(sets[i].u.cross(sets[j].u).z()) > 0.1) return true;
    }
  }
  return false;
}

Eigen::Vector3d KnownLateralToAlongW(const Eigen::Vector3d& w, double camera_x, double lateral) {
  return Eigen::Vector3d(w.x() * camera_x + w.y() * lateral, 0.0, 0.0);
}

}  // namespace

constexpr EnumName<Situation> kSituationNames[] = {
    {Situation::kAuto, "auto"}, {Situation::kA, "a"}, {Situation::kB, "b"},
    {Situation::kC, "c"},       {Situation::kD, "d"}, {Situation::kE, "e"}};
constexpr EnumName<MultiSetMode> kMultiSetNames[] = {{MultiSetMode::kAll, "all"},
                                                     {MultiSetMode::kBest, "best"}};

const char* SituationName(Situation situation) { return NameOf(kSituationNames, situation); }

Situation ParseSituation(const std::string& name) {
  return ParseName(kSituationNames, name, "situation");
}

const char* MultiSetModeName(MultiSetMode mode) { return NameOf(kMultiSetNames, mode); }

MultiSetMode ParseMultiSetMode(const std::string& name) {
  return ParseName(kMultiSetNames, name, "multi-set mode");
}

void ClosedFormOptions::Check() const {
  if (!(min_offset_span >= 0.0 && std::isfinite(min_offset_span))) {
    throw InputError("min_offset_span: must be a finite number >= 0");
  }
  if (!(min_normal_condition > 0.0 && min_normal_condition < 1.0)) {
    throw InputError("min_normal_condition: must lie in (0, 1)");
  }
  if (!(min_cheirality_fraction > 0.0 && min_cheirality_fraction <= 1.0)) {
    throw InputError("min_cheirality_fraction: must lie in (0, 1]");
  }
  if (!(outlier_threshold > 0.0 && std::isfinite(outlier_threshold))) {
    throw InputError("outlier_threshold: must be a positive number of pixels");
  }
}

double RollTangentFromThreeLines(const Eigen::Vector3d& B, const Eigen::Vector3d& a) {
  // (B1 - B2)(a1 - a3)(1 + B3 T) = (B1 - B3)(a1 - a2)(1 + B2 T), linear in T.
  const double p = (B[0] - B[1]) * (a[0] - a[2]);
  const double q = (B[0] - B[2]) * (a[0] - a[1]);
  const double den = p * B[2] - q * B[1];
  if (!(std::abs(den) > 1e-300)) throw DegenerateError("eq. (8) is singular for these lines");
  return (q - p) / den;
}

void CheckLineSetObservations(const Eigen::Matrix3d& K, const LineSetView& view,
                              const ClosedFormOptions& options) {
  options.Check();
  if (view.offsets.size() != view.points.size()) {
    throw Error("LineSetView: offsets and points differ in size");
  }
  if (view.points.size() >= 2) CheckOffsets(view.offsets, options);
  std::vector<Eigen::Vector3d> normals;
  for (size_t k = 0; k < view.points.size(); ++k) {
    const size_t needed = view.vanishing_point ? 1 : 2;
    if (view.points[k].size() < needed) continue;  // fixes no image line on its own
    normals.push_back((K.transpose() * FitViewLine(view, k, options)).normalized());
  }
  if (normals.size() == 2 &&
      !(normals[0].cross(normals[1]).norm() > options.min_normal_condition)) {
    throw DegenerateError("the two image lines coincide: no vanishing point");
  }
  if (normals.size() >= 3) VanishingDirection(normals, options);
}

std::string YawRollWarning(const GroundPose& pose) {
  if (!(90.0 - std::abs(pose.pitch) < kYawRollSeparationDeg)) return "";
  const bool down = pose.pitch < 0.0;
  const double combined = std::remainder(down ? pose.roll - pose.yaw : pose.roll + pose.yaw, 360.0);
  char text[320];
  std::snprintf(text, sizeof text,
                "the camera looks straight %s (pitch %.3f deg): yaw and roll turn it about the "
                "same axis there and are not separable; only roll %s yaw = %.3f deg is observed, "
                "the split into yaw %.3f and roll %.3f deg is arbitrary",
                down ? "down" : "up", pose.pitch, down ? "-" : "+", combined, pose.yaw, pose.roll);
  return text;
}

ClosedFormSolution SolveLineSets(const Eigen::Matrix3d& K, const std::vector<LineSetView>& views,
                                 double camera_x, std::optional<double> known_lateral,
                                 const ClosedFormOptions& options) {
  options.Check();
  // Every solution says when its yaw and roll are not separable.
  const auto finish = [](ClosedFormSolution s) {
    const std::string warning = YawRollWarning(s.Pose());
    if (!warning.empty()) s.warnings.push_back(warning);
    return s;
  };
  if (views.empty()) throw DegenerateError("no line set is observed");
  std::vector<SetSolution> sets;
  std::string first_error;
  std::vector<std::string> unused;  // the sets that failed while others did not
  for (const auto& view : views) {
    std::optional<double> along_w;
    if (known_lateral) {
      const Eigen::Vector3d u = GroundDirection(view.direction_deg);
      along_w =
          KnownLateralToAlongW(Eigen::Vector3d::UnitZ().cross(u), camera_x, *known_lateral).x();
    }
    try {
      sets.push_back(SolveOneSet(K, view, along_w, options));
    } catch (const DegenerateError& e) {
      if (views.size() == 1) throw;
      if (first_error.empty()) first_error = "line set " + view.name + ": " + e.what();
      unused.push_back("line set " + view.name + ": " + e.what() + "; not used");
    }
  }
  if (sets.empty()) throw DegenerateError(first_error);

  ClosedFormSolution out;
  out.warnings = std::move(unused);
  out.situation = sets.front().situation;
  if (sets.size() == 1) {
    const SetSolution& s = sets.front();
    // The set observes the camera's coordinates along w and Z; X comes from camera_x.
    if (std::abs(s.u.x()) < 1e-3) {
      throw DegenerateError(
          "a single line set across X (direction 90 deg) does not observe the lateral position; "
          "a second set in another direction is needed");
    }
    const double along_u = (camera_x - s.pose.along_w * s.w.x()) / s.u.x();
    out.pose.rotation = s.pose.rotation;
    out.pose.translation =
        along_u * s.u + s.pose.along_w * s.w + s.pose.height * Eigen::Vector3d::UnitZ();
    out.rms_px = s.rms_px;
    out.points = s.points;
    return finish(out);
  }

  // Several sets: one rotation (the best set's or the chordal mean of all), then the position
  // from every line of every set by linear least squares. With R known, a line's plane normal
  // in G, g = R n, is parallel to (along_w - a) Z - h w, so (g.w)(w.t) + (g.Z) h = (g.w) a.
  size_t best = 0;
  for (size_t i = 1; i < sets.size(); ++i) {
    const auto key = [](const SetSolution& s) { return std::make_pair(s.lines, s.offset_span); };
    if (key(sets[i]) > key(sets[best])) best = i;
  }
  if (options.multi_set == MultiSetMode::kBest) {
    out.pose.rotation = sets[best].pose.rotation;
  } else {
    std::vector<Eigen::Matrix3d> rotations;
    std::vector<double> weights;
    for (const auto& s : sets) {
      rotations.push_back(s.pose.rotation);
      weights.push_back(s.points);
    }
    out.pose.rotation = ChordalMean(rotations, weights);
  }
  const bool x_observed = DirectionsSpanPlane(sets);
  std::vector<Eigen::Vector4d> rows;  // coefficients of (t_x, t_y, h) and the right side
  for (const auto& s : sets) {
    for (size_t k = 0; k < s.normals.size(); ++k) {
      const Eigen::Vector3d g = out.pose.rotation * s.normals[k];
      const double gw = g.dot(s.w);
      rows.emplace_back(gw * s.w.x(), gw * s.w.y(), g.z(), gw * s.offsets[k]);
    }
  }
  Eigen::MatrixXd a(rows.size(), x_observed ? 3 : 2);
  Eigen::VectorXd rhs(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    if (x_observed) {
      a.row(r) << rows[r][0], rows[r][1], rows[r][2];
      rhs[r] = rows[r][3];
    } else {
      a.row(r) << rows[r][1], rows[r][2];
      rhs[r] = rows[r][3] - rows[r][0] * camera_x;
    }
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  if (!(s[s.size() - 1] > 1e-9 * s[0])) {
    throw DegenerateError(
        "the line sets do not observe the camera position (their directions are across X)");
  }
  const Eigen::VectorXd t = svd.solve(rhs);
  out.pose.translation =
      x_observed ? Eigen::Vector3d(t[0], t[1], t[2]) : Eigen::Vector3d(camera_x, t[0], t[1]);
  if (!(out.pose.translation.z() > 0.0)) {
    throw DegenerateError("the line sets together put the camera below the ground");
  }
  out.x_observed = x_observed;
  // Fit of every set's points with the final pose.
  double sum = 0.0;
  int count = 0;
  for (size_t i = 0; i < views.size(); ++i) {
    const LineSetView& view = views[i];
    const Eigen::Vector3d u = GroundDirection(view.direction_deg);
    for (size_t k = 0; k < view.points.size(); ++k) {
      const Eigen::Vector3d line = ImageOfGroundLine(K, out.pose, u, view.offsets[k]);
      for (const auto& p : view.points[k]) {
        const double r = SignedDistanceToLine(line, p);
        sum += r * r;
        ++count;
      }
    }
  }
  out.points = count;
  out.rms_px = count > 0 ? std::sqrt(sum / count) : 0.0;
  return finish(out);
}

ClosedFormSolution SolveLineSet(const Eigen::Matrix3d& K, const LineSetView& view, double camera_x,
                                std::optional<double> known_lateral,
                                const ClosedFormOptions& options) {
  return SolveLineSets(K, {view}, camera_x, known_lateral, options);
}

}  // namespace groundcal
