// The OpenCV baselines: static calibration from the checkerboard session, per-frame PnP on the
// ground points.
#include "groundcal/baselines.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>

#include "frame_loop.h"
#include "groundcal/enum_names.h"
#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"

namespace groundcal {
namespace {

std::string Number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

cv::Mat CameraMatrix(const CameraIntrinsics& camera) {
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F);
  k.at<double>(0, 0) = camera.fx;
  k.at<double>(1, 1) = camera.fy;
  k.at<double>(0, 2) = camera.cx;
  k.at<double>(1, 2) = camera.cy;
  return k;
}

// The dataset's coefficients as OpenCV takes them (an empty vector: no distortion).
cv::Mat DistortionVector(const CameraIntrinsics& camera) {
  if (camera.distortion.empty()) return cv::Mat::zeros(1, 4, CV_64F);
  cv::Mat d(1, static_cast<int>(camera.distortion.size()), CV_64F);
  for (size_t i = 0; i < camera.distortion.size(); ++i) {
    d.at<double>(0, static_cast<int>(i)) = camera.distortion[i];
  }
  return d;
}

Eigen::Vector3d ToEigen(const cv::Mat& v) {
  cv::Mat d;
  v.convertTo(d, CV_64F);
  return Eigen::Vector3d(d.at<double>(0), d.at<double>(1), d.at<double>(2));
}

cv::Mat ToCv(const Eigen::Vector3d& v) { return (cv::Mat_<double>(3, 1) << v.x(), v.y(), v.z()); }

// RMS distance (px) between the projections of `object` and the raw pixels `image`.
double ReprojectionRms(const std::vector<cv::Point3d>& object,
                       const std::vector<cv::Point2d>& image, const cv::Mat& rvec,
                       const cv::Mat& tvec, const cv::Mat& k, const cv::Mat& distortion) {
  std::vector<cv::Point2d> projected;
  cv::projectPoints(object, rvec, tvec, k, distortion, projected);
  double sum = 0.0;
  for (size_t i = 0; i < image.size(); ++i) {
    const cv::Point2d d = projected[i] - image[i];
    sum += d.dot(d);
  }
  return std::sqrt(sum / static_cast<double>(std::max<size_t>(image.size(), 1)));
}

// ---- the static calibration ------------------------------------------------------------------

// The session's own rules (pattern, corners, reference view) are Checkerboard::Check's, which
// Dataset::Check calls; here only that there is one.
void RequireCheckerboard(const Dataset& dataset) {
  if (!dataset.checkerboard) {
    throw InputError(
        "checkerboard: the dataset has no checkerboard session, which is needed for "
        "opencv_static");
  }
}

// calibrateCamera's flags for the dataset's distortion model (baselines.h, OpenCvDistortion).
int CalibrationFlags(const OpenCvStaticOptions& options, size_t coefficients) {
  // The views all lie in the ground plane: OpenCV's planar initialisation of K would be
  // degenerate, so start from the dataset's camera.
  int flags = cv::CALIB_USE_INTRINSIC_GUESS;
  if (options.fix_focal_length) flags |= cv::CALIB_FIX_FOCAL_LENGTH;
  if (options.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
  if (options.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  // The model: OpenCV fixes k4..k6, s1..s4 and tau themselves without the model flags.
  if (coefficients >= 8) flags |= cv::CALIB_RATIONAL_MODEL;
  if (coefficients >= 12) flags |= cv::CALIB_THIN_PRISM_MODEL;
  if (coefficients >= 14) flags |= cv::CALIB_TILTED_MODEL;
  if (options.distortion == OpenCvDistortion::kFixed) {
    flags |= cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3 | cv::CALIB_FIX_K4 |
             cv::CALIB_FIX_K5 | cv::CALIB_FIX_K6 | cv::CALIB_FIX_TANGENT_DIST |
             cv::CALIB_FIX_S1_S2_S3_S4 | cv::CALIB_FIX_TAUX_TAUY;
  } else if (coefficients == 0) {
    flags |= cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST;
  } else if (coefficients == 4) {
    flags |= cv::CALIB_FIX_K3;
  }
  return flags;
}

// The board's corners in board coordinates, OpenCV's row-major order: (c sq, r sq, 0).
template <typename Point>
std::vector<Point> BoardObjectPoints(const Checkerboard& board) {
  std::vector<Point> points;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.columns; ++c) {
      points.emplace_back(c * board.square, r * board.square, 0.0);
    }
  }
  return points;
}

}  // namespace

constexpr EnumName<OpenCvDistortion> kDistortionNames[] = {
    {OpenCvDistortion::kEstimate, "estimate"}, {OpenCvDistortion::kFixed, "fixed"}};

const char* OpenCvDistortionName(OpenCvDistortion mode) { return NameOf(kDistortionNames, mode); }

OpenCvDistortion ParseOpenCvDistortion(const std::string& name) {
  return ParseName(kDistortionNames, name, "distortion");
}

void OpenCvStaticOptions::Check() const {
  if (max_iterations <= 0) {
    throw InputError("max_iterations: must be > 0, got " + std::to_string(max_iterations));
  }
  if (!(epsilon >= 0.0) || !std::isfinite(epsilon)) {
    throw InputError("epsilon: must be finite and >= 0, got " + Number(epsilon));
  }
}

namespace {

// CalibrateOpenCvStatic on a dataset and options already checked.
OpenCvStaticCalibration CalibrateChecked(const Dataset& dataset,
                                         const OpenCvStaticOptions& options) {
  RequireCheckerboard(dataset);
  const Checkerboard& board = *dataset.checkerboard;
  const size_t reference = static_cast<size_t>(board.reference_view);

  OpenCvStaticCalibration out;
  out.camera = dataset.camera;
  cv::Mat rvec, tvec;
  try {
    if (options.fix_intrinsics) {
      const std::vector<cv::Point3d> object = BoardObjectPoints<cv::Point3d>(board);
      std::vector<cv::Point2d> image;
      for (const Eigen::Vector2d& p : board.views[reference]) image.emplace_back(p.x(), p.y());
      const cv::Mat k = CameraMatrix(dataset.camera);
      const cv::Mat distortion = DistortionVector(dataset.camera);
      if (!cv::solvePnP(object, image, k, distortion, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) {
        throw DegenerateError("checkerboard: cv::solvePnP found no pose of the reference view");
      }
      out.rms_px = ReprojectionRms(object, image, rvec, tvec, k, distortion);
      out.view_rms_px = {out.rms_px};
    } else {
      // cv::calibrateCamera takes single-precision points only.
      const std::vector<cv::Point3f> object = BoardObjectPoints<cv::Point3f>(board);
      std::vector<std::vector<cv::Point3f>> objects(board.views.size(), object);
      std::vector<std::vector<cv::Point2f>> images;
      for (const auto& view : board.views) {
        std::vector<cv::Point2f> image;
        for (const Eigen::Vector2d& p : view) {
          image.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
        }
        images.push_back(std::move(image));
      }
      const size_t n = dataset.camera.distortion.size();
      cv::Mat k = CameraMatrix(dataset.camera);
      // Padded to all 14 coefficients; calibrateCamera keeps those of the model the flags name.
      cv::Mat distortion = cv::Mat::zeros(1, 14, CV_64F);
      for (size_t i = 0; i < n; ++i) {
        distortion.at<double>(0, static_cast<int>(i)) = dataset.camera.distortion[i];
      }
      std::vector<cv::Mat> rvecs, tvecs;
      cv::Mat sigma_intrinsics, sigma_extrinsics, view_errors;
      const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS,
                                      options.max_iterations, options.epsilon);
      out.rms_px = cv::calibrateCamera(objects, images,
                                       cv::Size(dataset.camera.width, dataset.camera.height), k,
                                       distortion, rvecs, tvecs, sigma_intrinsics, sigma_extrinsics,
                                       view_errors, CalibrationFlags(options, n), criteria);
      out.camera.fx = k.at<double>(0, 0);
      out.camera.fy = k.at<double>(1, 1);
      out.camera.cx = k.at<double>(0, 2);
      out.camera.cy = k.at<double>(1, 2);
      cv::Mat d;
      distortion.convertTo(d, CV_64F);
      d = d.reshape(1, 1);
      for (size_t i = 0; i < n; ++i) {
        out.camera.distortion[i] =
            static_cast<int>(i) < d.cols ? d.at<double>(0, static_cast<int>(i)) : 0.0;
      }
      cv::Mat s;
      sigma_intrinsics.convertTo(s, CV_64F);
      s = s.reshape(1, 1);
      for (size_t i = 0; i < 4 + n && static_cast<int>(i) < s.cols; ++i) {
        out.intrinsics_sigma.push_back(s.at<double>(0, static_cast<int>(i)));
      }
      cv::Mat e;
      view_errors.convertTo(e, CV_64F);
      e = e.reshape(1, 1);
      for (int i = 0; i < e.cols; ++i) out.view_rms_px.push_back(e.at<double>(0, i));
      cv::Mat ex;
      sigma_extrinsics.convertTo(ex, CV_64F);
      ex = ex.reshape(1, 1);
      for (int i = 0; i < 6 && 6 * static_cast<int>(reference) + i < ex.cols; ++i) {
        out.reference_extrinsics_sigma.push_back(
            ex.at<double>(0, 6 * static_cast<int>(reference) + i));
      }
      rvecs[reference].convertTo(rvec, CV_64F);
      tvecs[reference].convertTo(tvec, CV_64F);
      if (options.refine_reference_view) {
        const std::vector<cv::Point3d> object_d = BoardObjectPoints<cv::Point3d>(board);
        std::vector<cv::Point2d> image_d;
        for (const Eigen::Vector2d& p : board.views[reference]) image_d.emplace_back(p.x(), p.y());
        cv::solvePnPRefineLM(object_d, image_d, k, distortion, rvec, tvec, criteria);
      }
    }
  } catch (const cv::Exception& e) {
    throw DegenerateError(std::string("checkerboard: ") +
                          (options.fix_intrinsics ? "cv::solvePnP" : "cv::calibrateCamera") +
                          " failed: " + e.what());
  }

  out.camera_from_board.rvec = ToEigen(rvec);
  out.camera_from_board.tvec = ToEigen(tvec);
  out.ground_from_camera = FromBoardOnGround(out.camera_from_board, board.board_origin_on_ground);
  out.pose = out.ground_from_camera.ToPose(/*with_x=*/true);
  if (!IsFinite(out.pose) || !std::isfinite(out.rms_px)) {
    throw DegenerateError("checkerboard: the calibrated pose is not finite");
  }
  if (!(out.pose.height > 0.0)) {
    throw DegenerateError("checkerboard: the calibrated camera is not above the ground (height " +
                          Number(out.pose.height) + " m)");
  }
  return out;
}

std::string Source(const std::string& dataset_name) {
  return dataset_name.empty() ? "<dataset>" : dataset_name;
}

}  // namespace

OpenCvStaticCalibration CalibrateOpenCvStatic(const Dataset& dataset,
                                              const OpenCvStaticOptions& options) {
  options.Check();
  dataset.Check();
  return CalibrateChecked(dataset, options);
}

Result SolveOpenCvStatic(const Dataset& dataset, const OpenCvStaticOptions& options,
                         const std::string& dataset_name, OpenCvStaticCalibration* calibration) {
  const auto start = std::chrono::steady_clock::now();
  options.Check();
  dataset.Check(Source(dataset_name));
  const OpenCvStaticCalibration calibrated = CalibrateChecked(dataset, options);
  // The drive's X is not observed by a calibration at rest: the frames' poses leave it out.
  GroundPose pose = calibrated.pose;
  pose.x.reset();
  Result result;
  result.dataset = dataset_name;
  result.method = "opencv_static";
  result.mount = pose;
  for (const Frame& frame : dataset.frames) {
    FrameResult fr;
    fr.id = frame.id;
    fr.ok = true;
    fr.pose = pose;
    result.frames.push_back(std::move(fr));
  }
  result.UpdateCounts();
  result.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (calibration) *calibration = calibrated;
  return result;
}

// ---- per-frame PnP ---------------------------------------------------------------------------

constexpr EnumName<PnpMethod> kPnpNames[] = {
    {PnpMethod::kIppe, "ippe"}, {PnpMethod::kIterative, "iterative"}, {PnpMethod::kSqpnp, "sqpnp"}};

const char* PnpMethodName(PnpMethod method) { return NameOf(kPnpNames, method); }

PnpMethod ParsePnpMethod(const std::string& name) {
  return ParseName(kPnpNames, name, "pnp method");
}

const char* PnpResultMethod(PnpMethod method) {
  switch (method) {
    case PnpMethod::kIppe:
      return "opencv_pnp_ippe";
    case PnpMethod::kIterative:
      return "opencv_pnp_iterative";
    case PnpMethod::kSqpnp:
      return "opencv_pnp_sqpnp";
  }
  return "?";
}

int PnpMinimumPoints(PnpMethod method) { return method == PnpMethod::kSqpnp ? 3 : 4; }

void OpenCvPnpOptions::Check() const {
  if (method != PnpMethod::kIppe && method != PnpMethod::kIterative &&
      method != PnpMethod::kSqpnp) {
    throw InputError("method: unknown PnP method " + std::to_string(static_cast<int>(method)));
  }
  if (!(min_spread > 0.0) || !std::isfinite(min_spread)) {
    throw InputError("min_spread: must be finite and > 0, got " + Number(min_spread));
  }
}

OpenCvPnpSolution SolveFrameOpenCvPnp(const Dataset& dataset, const Frame& frame,
                                      const OpenCvPnpOptions& options) {
  const std::string where = "frame " + frame.id + ": ";
  const char* name = PnpResultMethod(options.method);
  const size_t n = frame.ground_points.size();
  const size_t need = static_cast<size_t>(PnpMinimumPoints(options.method));
  if (n < need) {
    throw DegenerateError(where + std::to_string(n) + " ground point" + (n == 1 ? "" : "s") + ", " +
                          name + " needs " + std::to_string(need));
  }
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const GroundPointObservation& g : frame.ground_points) {
    if (!g.ground.allFinite() || !g.pixel.allFinite()) {
      throw DegenerateError(where + "a ground point is not finite");
    }
    object.emplace_back(g.ground.x(), g.ground.y(), 0.0);
    image.emplace_back(g.pixel.x(), g.pixel.y());
    centroid += g.ground;
  }
  centroid /= static_cast<double>(n);
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const GroundPointObservation& g : frame.ground_points) {
    scatter += (g.ground - centroid) * (g.ground - centroid).transpose();
  }
  scatter /= static_cast<double>(n);
  const double spread = std::sqrt(
      std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter, Eigen::EigenvaluesOnly)
                        .eigenvalues()(0)));
  if (spread < options.min_spread) {
    throw DegenerateError(where + "the ground points are collinear (spread " + Number(spread) +
                          " m across their line), " + name + " needs them spread in the plane");
  }

  const cv::Mat k = CameraMatrix(dataset.camera);
  const cv::Mat distortion = DistortionVector(dataset.camera);
  int flag = cv::SOLVEPNP_IPPE;
  if (options.method == PnpMethod::kIterative) flag = cv::SOLVEPNP_ITERATIVE;
  if (options.method == PnpMethod::kSqpnp) flag = cv::SOLVEPNP_SQPNP;
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(object, image, k, distortion, rvec, tvec, false, flag)) {
      throw DegenerateError(where + name + " found no pose");
    }
  } catch (const cv::Exception& e) {
    throw DegenerateError(where + "cv::solvePnP failed: " + e.what());
  }
  if (rvec.total() != 3 || tvec.total() != 3)
    throw DegenerateError(where + name + " found no pose");

  OpenCvPnpSolution solution;
  OpenCvExtrinsics camera_from_ground;
  camera_from_ground.rvec = ToEigen(rvec);
  camera_from_ground.tvec = ToEigen(tvec);
  solution.pose = FromOpenCv(camera_from_ground).ToPose(/*with_x=*/true);
  solution.rms_px = ReprojectionRms(object, image, ToCv(camera_from_ground.rvec),
                                    ToCv(camera_from_ground.tvec), k, distortion);
  if (!IsFinite(solution.pose) || !std::isfinite(solution.rms_px)) {
    throw DegenerateError(where + name + ": the pose is not finite");
  }
  if (!(solution.pose.height > 0.0)) {
    throw DegenerateError(where + name + " put the camera below the ground (height " +
                          Number(solution.pose.height) + " m)");
  }
  return solution;
}

Result SolveOpenCvPnp(const Dataset& dataset, const OpenCvPnpOptions& options,
                      const std::string& dataset_name) {
  options.Check();
  dataset.Check(Source(dataset_name));
  return internal::SolveEachFrame(dataset, PnpResultMethod(options.method), dataset_name,
                                  [&](const Frame& frame, FrameResult* fr) {
                                    const OpenCvPnpSolution s =
                                        SolveFrameOpenCvPnp(dataset, frame, options);
                                    fr->pose = s.pose;
                                    fr->rms_px = s.rms_px;
                                  });
}

}  // namespace groundcal
