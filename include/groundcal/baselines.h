// The OpenCV baselines that the project compares itself with (dataset-format.md, "Result"):
//
//  - "opencv_static": the paper's comparison. A checkerboard lying on the ground is calibrated
//    once, at rest (the dataset's `checkerboard` session), with cv::calibrateCamera over all
//    views or cv::solvePnP on the reference view; the reference view's extrinsics give the
//    camera-to-ground pose (FromBoardOnGround), and that one pose is used, unchanged, for every
//    frame of the drive.
//  - "opencv_pnp_ippe", "opencv_pnp_iterative", "opencv_pnp_sqpnp": cv::solvePnP on each frame's
//    ground points (markers at known (X, Y, 0) in G), one pose per frame, with its X.
//
// Both read raw (distorted) pixels and hand OpenCV the dataset's distortion coefficients.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/result.h"

namespace groundcal {

// ---- static calibration from the checkerboard session ---------------------------------------

// What cv::calibrateCamera does with the distortion coefficients.
enum class OpenCvDistortion {
  // Estimate the coefficients of the dataset's model, starting from its values: 0 coefficients
  // -> none estimated (all fixed at zero), 4 -> k1 k2 p1 p2 (k3 fixed at 0), 5 -> k1 k2 p1 p2 k3,
  // 8 -> + k4 k5 k6 (CALIB_RATIONAL_MODEL), 12 -> + s1..s4 (CALIB_THIN_PRISM_MODEL),
  // 14 -> + tau_x tau_y (CALIB_TILTED_MODEL).
  kEstimate,
  // Keep the dataset's coefficients as they are (CALIB_FIX_K1..K6, CALIB_FIX_TANGENT_DIST,
  // CALIB_FIX_S1_S2_S3_S4, CALIB_FIX_TAUX_TAUY); only the extrinsics (and K, where it is not
  // held) are estimated.
  kFixed,
};
const char* OpenCvDistortionName(OpenCvDistortion mode);          // "estimate", "fixed"
OpenCvDistortion ParseOpenCvDistortion(const std::string& name);  // throws InputError

struct OpenCvStaticOptions {
  // false: cv::calibrateCamera over all views, K (and the distortion, see `distortion`) starting
  // from the dataset's camera (CALIB_USE_INTRINSIC_GUESS: the views all lie in the one ground
  // plane, from which OpenCV's own planar initialisation cannot find K), giving the reference
  // view's extrinsics. true: cv::solvePnP (SOLVEPNP_ITERATIVE) on the reference view alone, with
  // the dataset's intrinsics and distortion.
  bool fix_intrinsics = false;
  // cv::calibrateCamera only: what to do with the distortion coefficients.
  OpenCvDistortion distortion = OpenCvDistortion::kEstimate;
  // cv::calibrateCamera only: keep fx, fy (CALIB_FIX_FOCAL_LENGTH), cx, cy
  // (CALIB_FIX_PRINCIPAL_POINT) or fx / fy (CALIB_FIX_ASPECT_RATIO) at the dataset's values.
  // The session's views all lie in the one ground plane, so together they observe that plane's
  // homography and the distortion, and nothing else: with K free, two combinations of
  // fx, fy, cx, cy and the pose are observed through the distortion alone (not at all without
  // distortion), and 0.1 px of corner noise moves the pose by 0.3 to 2.4 deg and 1.5 to 6.5 cm
  // (undulating_road, paper_track; see baselines_test.cc). So K is held by default and
  // calibrateCamera estimates the distortion from all views (and each view's extrinsics); set
  // both false for OpenCV's full calibration with K free.
  bool fix_focal_length = true;
  bool fix_principal_point = true;
  bool fix_aspect_ratio = false;
  // cv::calibrateCamera only: polish the reference view's extrinsics with cv::solvePnPRefineLM
  // on the double-precision corners, with the calibrated K and distortion. calibrateCamera takes
  // single-precision points only (rounding of up to 6e-5 px on a 1280 px image), which alone
  // moves the pose by ~1e-5 deg; the refinement removes that.
  bool refine_reference_view = true;
  // The stopping rule of cv::calibrateCamera and of the refinement (cv::TermCriteria COUNT +
  // EPS): at most this many Levenberg-Marquardt iterations (> 0; OpenCV's default is 30) ...
  int max_iterations = 100;
  // ... or until the relative change of the parameters is below this (>= 0; OpenCV's default
  // DBL_EPSILON).
  double epsilon = std::numeric_limits<double>::epsilon();

  // Throws InputError naming the field.
  void Check() const;
};

// What the static calibration found, for reports and diagnostics.
struct OpenCvStaticCalibration {
  // The camera-to-ground pose of the reference view, with x: the camera's X in G at rest, as
  // measured from the reference board (board_origin_on_ground is given in G).
  GroundPose pose;
  GroundFromCamera ground_from_camera;
  OpenCvExtrinsics camera_from_board;  // the reference view's rvec, tvec as OpenCV returns them
  // The intrinsics and distortion used for the pose: calibrated (cv::calibrateCamera) or the
  // dataset's (fix_intrinsics). The distortion vector has the dataset's length.
  CameraIntrinsics camera;
  // cv::calibrateCamera's standard deviations of fx, fy, cx, cy (px) and of the estimated
  // distortion coefficients (in the order of `camera.distortion`; 0 for fixed ones). Empty with
  // fix_intrinsics. Large values show the single-plane degeneracy (see OpenCvStaticOptions).
  std::vector<double> intrinsics_sigma;
  // cv::calibrateCamera's standard deviations of the reference view's rvec (rad) and tvec (m),
  // before the refinement. Empty with fix_intrinsics.
  std::vector<double> reference_extrinsics_sigma;
  // RMS reprojection error (px) over every corner of every view used (all views with
  // cv::calibrateCamera, the reference view with fix_intrinsics), and per view.
  double rms_px = 0.0;
  std::vector<double> view_rms_px;
};

// The static calibration alone. Throws InputError when the dataset has no checkerboard session
// or the session is malformed, DegenerateError when OpenCV fails or the pose is not finite or
// not above the ground.
OpenCvStaticCalibration CalibrateOpenCvStatic(const Dataset& dataset,
                                              const OpenCvStaticOptions& options = {});

// The "opencv_static" result: every frame ok with the static pose (without x: the drive's X is
// not observed by a calibration at rest), and `mount` = that pose. `calibration`, when given,
// receives the diagnostics. Throws as CalibrateOpenCvStatic (one calibration serves all frames,
// so its failure is the dataset's, not a frame's).
Result SolveOpenCvStatic(const Dataset& dataset, const OpenCvStaticOptions& options = {},
                         const std::string& dataset_name = "",
                         OpenCvStaticCalibration* calibration = nullptr);

// ---- per-frame PnP on the ground points -----------------------------------------------------

enum class PnpMethod {
  kIppe,       // SOLVEPNP_IPPE: planar, >= 4 points
  kIterative,  // SOLVEPNP_ITERATIVE: homography (DLT) start for planar points + LM, >= 4 points
  kSqpnp,      // SOLVEPNP_SQPNP: >= 3 points
};
const char* PnpMethodName(PnpMethod method);        // "ippe", "iterative", "sqpnp"
PnpMethod ParsePnpMethod(const std::string& name);  // throws InputError
const char* PnpResultMethod(PnpMethod method);      // "opencv_pnp_ippe", ...
int PnpMinimumPoints(PnpMethod method);             // 4, 4, 3

struct OpenCvPnpOptions {
  PnpMethod method = PnpMethod::kIppe;  // which cv::solvePnP solver
  // Ground points whose (X, Y) spread has a smaller singular value than this (m, RMS about
  // their centroid) are collinear: the pose about their line is not observed (> 0).
  double min_spread = 1e-6;

  // Throws InputError naming the field.
  void Check() const;
};

struct OpenCvPnpSolution {
  GroundPose pose;      // with x: PnP observes the camera's X
  double rms_px = 0.0;  // RMS reprojection error of the ground points, raw pixels
};

// One frame. Throws DegenerateError naming the frame when it has too few ground points, they
// are collinear, OpenCV fails, or the pose is not finite or not above the ground.
OpenCvPnpSolution SolveFrameOpenCvPnp(const Dataset& dataset, const Frame& frame,
                                      const OpenCvPnpOptions& options = {});

// Every frame (method PnpResultMethod(options.method)); a frame that cannot be solved gets its
// error and the others are still solved. Throws InputError for bad options or a bad camera.
Result SolveOpenCvPnp(const Dataset& dataset, const OpenCvPnpOptions& options = {},
                      const std::string& dataset_name = "");

}  // namespace groundcal
