// The geometry (geometry.md) on NumPy arrays: the camera-to-ground transform of a pose, its
// inverse and OpenCV's rvec/tvec, the projection of ground points, and the lens's distortion.
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "bindings.h"
#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "groundcal/export.h"
#include "groundcal/pose.h"
#include "groundcal/projection.h"

namespace groundcal::python {
namespace {

std::string Number(double v) { return py::repr(py::float_(v)).cast<std::string>(); }

// A pose whose numbers are all finite (and default_x); InputError naming the first that is not.
void CheckFinite(const GroundPose& pose, double default_x) {
  const std::pair<const char*, double> numbers[] = {
      {"pose.yaw", pose.yaw},         {"pose.pitch", pose.pitch},
      {"pose.roll", pose.roll},       {"pose.height", pose.height},
      {"pose.lateral", pose.lateral}, {"pose.x", pose.x.value_or(0.0)},
      {"default_x", default_x}};
  for (const auto& [name, v] : numbers) {
    if (!std::isfinite(v))
      throw InputError(std::string(name) + ": expected a finite number, got " + Number(v));
  }
}

Eigen::Matrix4d GroundFromCameraOf(const GroundPose& pose, double default_x) {
  CheckFinite(pose, default_x);
  return GroundFromCameraMatrix(GroundFromCamera::FromPose(pose, default_x));
}

// A 4x4 ground-from-camera transform: finite, a rotation (orthonormal to 1e-6, determinant +1)
// and a last row (0, 0, 0, 1); InputError saying which it is not.
void CheckTransform(const Eigen::Matrix4d& t) {
  const char* name = "ground_from_camera";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(t(r, c))) {
        throw InputError(std::string(name) + "[" + std::to_string(r) + "][" + std::to_string(c) +
                         "]: expected a finite number, got " + Number(t(r, c)));
      }
    }
  }
  const Eigen::Matrix3d rotation = t.topLeftCorner<3, 3>();
  const double off =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-6 || rotation.determinant() <= 0.0) {
    throw InputError(std::string(name) +
                     ": its top-left 3x3 is not a rotation (orthonormal with determinant +1)");
  }
  if ((t.row(3) - Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0)).cwiseAbs().maxCoeff() > 1e-12) {
    throw InputError(std::string(name) + ": its last row is not (0, 0, 0, 1)");
  }
}

}  // namespace

void BindGeometry(py::module_& m) {
  using py::arg;
  m.def("ground_from_camera", &GroundFromCameraOf, arg("pose"), arg("default_x") = 0.0,
        "The 4x4 transform p_g = T p_c of a pose (R_gc = Rz(yaw) Ry(-pitch) Rx(roll) N, the "
        "optical centre (x, lateral, height)); `default_x` where the pose has no x.");
  m.def(
      "camera_from_ground",
      [](const GroundPose& pose, double default_x) {
        CheckFinite(pose, default_x);
        return CameraFromGroundMatrix(GroundFromCamera::FromPose(pose, default_x));
      },
      arg("pose"), arg("default_x") = 0.0, "The inverse of ground_from_camera: p_c = T p_g.");
  m.def(
      "pose_from_matrix",
      [](const Eigen::Matrix4d& ground_from_camera, bool with_x) {
        CheckTransform(ground_from_camera);
        GroundFromCamera g;
        g.rotation = ground_from_camera.topLeftCorner<3, 3>();
        g.translation = ground_from_camera.topRightCorner<3, 1>();
        return g.ToPose(with_x);
      },
      arg("ground_from_camera"), arg("with_x") = false,
      "The pose of a 4x4 ground-from-camera transform (x only with `with_x`); InputError when it "
      "is not a finite rigid transform.");
  m.def(
      "to_opencv",
      [](const GroundPose& pose, double default_x) {
        CheckFinite(pose, default_x);
        const OpenCvExtrinsics e = ToOpenCv(GroundFromCamera::FromPose(pose, default_x));
        return py::make_tuple(e.rvec, e.tvec);
      },
      arg("pose"), arg("default_x") = 0.0,
      "OpenCV's camera-from-ground (rvec, tvec): what cv::solvePnP returns for ground points.");
  m.def(
      "from_opencv",
      [](const Eigen::Vector3d& rvec, const Eigen::Vector3d& tvec, bool with_x) {
        if (!rvec.allFinite() || !tvec.allFinite()) {
          throw InputError(std::string(rvec.allFinite() ? "tvec" : "rvec") +
                           ": expected finite numbers");
        }
        return FromOpenCv(OpenCvExtrinsics{rvec, tvec}).ToPose(with_x);
      },
      arg("rvec"), arg("tvec"), arg("with_x") = false, "The pose of OpenCV's (rvec, tvec).");
  m.def(
      "project",
      [](const CameraIntrinsics& camera, const GroundPose& pose, const py::object& ground,
         double default_x) {
        const std::vector<Eigen::Vector2d> points = PointsFromArray(ground, "ground");
        CheckFinite(pose, default_x);
        if (!(pose.height > 0.0)) {
          throw InputError("pose.height: the camera has to be above the ground (> 0 m), got " +
                           Number(pose.height));
        }
        std::vector<Eigen::Vector2d> pixels(points.size());
        std::vector<bool> seen(points.size(), false);
        {
          py::gil_scoped_release unlocked;
          const GroundFromCamera g = GroundFromCamera::FromPose(pose, default_x);
          const Eigen::Matrix3d K = camera.K();
          for (std::size_t i = 0; i < points.size(); ++i) {
            if (const auto p = ProjectGroundPoint(K, g, points[i])) {
              pixels[i] = *p;
              seen[i] = true;
            }
          }
          if (camera.HasDistortion()) pixels = DistortPixels(camera, pixels);
        }
        const double nan = std::numeric_limits<double>::quiet_NaN();
        for (std::size_t i = 0; i < points.size(); ++i) {
          if (!seen[i]) pixels[i] = {nan, nan};
        }
        return PointsToArray(pixels);
      },
      arg("camera"), arg("pose"), arg("ground"), arg("default_x") = 0.0,
      "Raw (distorted) pixels of ground points (X, Y, 0), an (N, 2) array; NaN where a point is "
      "not in front of the camera. InputError for a pose with a number that is not finite or a "
      "height that is not > 0.");
  m.def(
      "undistort_pixels",
      [](const CameraIntrinsics& camera, const py::object& raw) {
        const std::vector<Eigen::Vector2d> points = PointsFromArray(raw, "raw");
        std::vector<Eigen::Vector2d> ideal;
        {
          py::gil_scoped_release unlocked;
          ideal = UndistortPixels(camera, points);
        }
        return PointsToArray(ideal);
      },
      arg("camera"), arg("raw"), "Raw pixels to ideal pinhole pixels with the same K.");
  m.def(
      "distort_pixels",
      [](const CameraIntrinsics& camera, const py::object& ideal) {
        const std::vector<Eigen::Vector2d> points = PointsFromArray(ideal, "ideal");
        std::vector<Eigen::Vector2d> raw;
        {
          py::gil_scoped_release unlocked;
          raw = DistortPixels(camera, points);
        }
        return PointsToArray(raw);
      },
      arg("camera"), arg("ideal"), "Ideal pinhole pixels to raw pixels (OpenCV's model).");
}

}  // namespace groundcal::python
