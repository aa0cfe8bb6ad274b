// The classes of the module: a pose, a camera, a dataset's pieces and a result's, a target and a
// scenario. Fields are the C++ structs' own (dataset-format.md names them); points are NumPy
// arrays of shape (N, 2).
#include <sstream>
#include <string>

#include "bindings.h"
#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "groundcal/pose.h"
#include "groundcal/simulator.h"
#include "groundcal/target.h"
#include "lists.h"

namespace groundcal::python {

py::array_t<double> PointsToArray(const std::vector<Eigen::Vector2d>& points) {
  py::array_t<double> array({static_cast<py::ssize_t>(points.size()), py::ssize_t{2}});
  auto out = array.mutable_unchecked<2>();
  for (std::size_t i = 0; i < points.size(); ++i) {
    out(i, 0) = points[i].x();
    out(i, 1) = points[i].y();
  }
  return array;
}

std::vector<Eigen::Vector2d> PointsFromArray(const py::handle& points, const char* what) {
  const auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(points);
  if (!array) throw InputError(std::string(what) + ": expected an array of numbers");
  if (array.size() == 0) return {};
  if (array.ndim() != 2 || array.shape(1) != 2) {
    std::string shape;
    for (py::ssize_t k = 0; k < array.ndim(); ++k) {
      shape += (k ? ", " : "") + std::to_string(array.shape(k));
    }
    throw InputError(std::string(what) + ": expected an array of shape (N, 2), got (" + shape +
                     ")");
  }
  const auto in = array.unchecked<2>();
  std::vector<Eigen::Vector2d> out(static_cast<std::size_t>(array.shape(0)));
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {in(i, 0), in(i, 1)};
  return out;
}

namespace {

std::string Repr(double v) { return py::repr(py::float_(v)).cast<std::string>(); }

std::string PoseRepr(const GroundPose& p) {
  std::string text = "GroundPose(yaw=" + Repr(p.yaw) + ", pitch=" + Repr(p.pitch) +
                     ", roll=" + Repr(p.roll) + ", height=" + Repr(p.height) +
                     ", lateral=" + Repr(p.lateral);
  if (p.x) text += ", x=" + Repr(*p.x);
  return text + ")";
}

bool SamePose(const GroundPose& a, const GroundPose& b) {
  return a.yaw == b.yaw && a.pitch == b.pitch && a.roll == b.roll && a.height == b.height &&
         a.lateral == b.lateral && a.x == b.x;
}

// copy.copy and copy.deepcopy of a value type: a copy of the C++ object. (An element taken from
// a list is the list's own: copy it to change it apart from the list.)
template <typename T, typename Class>
void Copyable(Class& cls) {
  cls.def("__copy__", [](const T& t) { return T(t); });
  cls.def(
      "__deepcopy__", [](const T& t, const py::dict&) { return T(t); }, py::arg("memo"));
}

void BindPose(py::module_& m) {
  py::class_<GroundPose>(m, "GroundPose",
                         "The camera's pose on the ground (geometry.md, 'Pose'): yaw, pitch, roll "
                         "in degrees, height and lateral (and x where observed) in metres.")
      .def(py::init([](double yaw, double pitch, double roll, double height, double lateral,
                       std::optional<double> x) {
             return GroundPose{yaw, pitch, roll, height, lateral, x};
           }),
           py::arg("yaw") = 0.0, py::arg("pitch") = 0.0, py::arg("roll") = 0.0,
           py::arg("height") = 0.0, py::arg("lateral") = 0.0, py::arg("x") = py::none())
      .def_readwrite("yaw", &GroundPose::yaw, "deg, about Z; optical axis turned left positive")
      .def_readwrite("pitch", &GroundPose::pitch, "deg, optical axis up positive")
      .def_readwrite("roll", &GroundPose::roll,
                     "deg, clockwise seen from behind along the direction of travel")
      .def_readwrite("height", &GroundPose::height, "m, Z of the optical centre")
      .def_readwrite("lateral", &GroundPose::lateral, "m, Y of the optical centre, left positive")
      .def_readwrite("x", &GroundPose::x,
                     "m, X of the optical centre where observed (line sets in two directions), "
                     "else None")
      .def("__repr__", &PoseRepr)
      .def("__eq__", &SamePose)
      .def("__copy__", [](const GroundPose& p) { return p; })
      .def("__deepcopy__", [](const GroundPose& p, py::dict) { return p; })
      .def(py::pickle(
          [](const GroundPose& p) {
            return py::make_tuple(p.yaw, p.pitch, p.roll, p.height, p.lateral, p.x);
          },
          [](const py::tuple& t) {
            return GroundPose{t[0].cast<double>(), t[1].cast<double>(),
                              t[2].cast<double>(), t[3].cast<double>(),
                              t[4].cast<double>(), t[5].cast<std::optional<double>>()};
          }));
}

void BindCamera(py::module_& m) {
  py::class_<CameraIntrinsics>(m, "Camera",
                               "A pinhole camera with OpenCV's distortion model: image size, "
                               "fx, fy, cx, cy (pixels) and the distortion coefficients in "
                               "OpenCV's order.")
      .def(py::init([](int width, int height, double fx, double fy, double cx, double cy,
                       std::vector<double> distortion) {
             CameraIntrinsics c;
             c.width = width;
             c.height = height;
             c.fx = fx;
             c.fy = fy;
             c.cx = cx;
             c.cy = cy;
             c.distortion = std::move(distortion);
             return c;
           }),
           py::arg("width") = 0, py::arg("height") = 0, py::arg("fx") = 0.0, py::arg("fy") = 0.0,
           py::arg("cx") = 0.0, py::arg("cy") = 0.0, py::arg("distortion") = std::vector<double>{})
      .def_readwrite("width", &CameraIntrinsics::width)
      .def_readwrite("height", &CameraIntrinsics::height)
      .def_readwrite("fx", &CameraIntrinsics::fx)
      .def_readwrite("fy", &CameraIntrinsics::fy)
      .def_readwrite("cx", &CameraIntrinsics::cx)
      .def_readwrite("cy", &CameraIntrinsics::cy)
      .def_readwrite("distortion", &CameraIntrinsics::distortion,
                     "(k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, tau_x, tau_y]]]]); a list (a "
                     "copy: assign a whole list)")
      .def_property_readonly("K", &CameraIntrinsics::K, "the 3x3 camera matrix")
      .def("has_distortion", &CameraIntrinsics::HasDistortion)
      .def("check", &CameraIntrinsics::Check, py::arg("source") = "<camera>",
           py::arg("path") = "camera",
           "Raises InputError naming the field and the limit it breaks.")
      .def("__repr__", [](const CameraIntrinsics& c) {
        return "Camera(width=" + std::to_string(c.width) + ", height=" + std::to_string(c.height) +
               ", fx=" + Repr(c.fx) + ", fy=" + Repr(c.fy) + ", cx=" + Repr(c.cx) +
               ", cy=" + Repr(c.cy) +
               ", distortion=" + py::repr(py::cast(c.distortion)).cast<std::string>() + ")";
      });
}

void BindDatasetTypes(py::module_& m) {
  py::class_<LineSet>(m, "LineSet",
                      "A family of parallel ground lines: direction (deg from X towards Y) and "
                      "signed offsets (m) along its normal.")
      .def(py::init([](std::string name, double direction_deg, std::vector<double> offsets,
                       double offset_sigma, std::vector<std::vector<int>> offset_groups) {
             LineSet s;
             s.name = std::move(name);
             s.direction_deg = direction_deg;
             s.offsets = std::move(offsets);
             s.offset_sigma = offset_sigma;
             s.offset_groups = std::move(offset_groups);
             return s;
           }),
           py::arg("name") = "", py::arg("direction_deg") = 0.0,
           py::arg("offsets") = std::vector<double>{}, py::arg("offset_sigma") = 0.0,
           py::arg("offset_groups") = std::vector<std::vector<int>>{})
      .def_readwrite("name", &LineSet::name)
      .def_readwrite("direction_deg", &LineSet::direction_deg)
      .def_readwrite("offsets", &LineSet::offsets, "m; a list (a copy: assign a whole list)")
      .def_readwrite("offset_sigma", &LineSet::offset_sigma)
      .def_readwrite("offset_groups", &LineSet::offset_groups)
      .def("__repr__", [](const LineSet& s) {
        return "LineSet(name=" + py::repr(py::str(s.name)).cast<std::string>() +
               ", direction_deg=" + Repr(s.direction_deg) +
               ", offsets=" + py::repr(py::cast(s.offsets)).cast<std::string>() + ")";
      });
  BindList<LineSet>(m, "LineSetList");

  py::class_<LineObservation>(m, "LineObservation",
                              "Raw (distorted) pixels observed on line `index` of set `set`.")
      .def(py::init([](std::string set, int index, const py::object& points) {
             return LineObservation{std::move(set), index, PointsFromArray(points, "points")};
           }),
           py::arg("set") = "", py::arg("index") = 0, py::arg("points") = py::list())
      .def_readwrite("set", &LineObservation::set)
      .def_readwrite("index", &LineObservation::index)
      .def_property(
          "points", [](const LineObservation& l) { return PointsToArray(l.points); },
          [](LineObservation& l, const py::object& a) { l.points = PointsFromArray(a, "points"); },
          "raw pixels, an (N, 2) float64 array (a copy: assign a whole array)");
  BindList<LineObservation>(m, "LineObservationList");

  py::class_<VanishingPointObservation> vanishing_point(
      m, "VanishingPointObservation", "A measured vanishing point of set `set`: its raw pixel.");
  vanishing_point
      .def(py::init([](std::string set, const Eigen::Vector2d& point) {
             return VanishingPointObservation{std::move(set), point};
           }),
           py::arg("set") = "", py::arg("point") = Eigen::Vector2d::Zero().eval())
      .def_readwrite("set", &VanishingPointObservation::set);
  PointMember(vanishing_point, "point", &VanishingPointObservation::point,
              "raw pixel, a read-only (2,) array (a copy: assign a new one)");
  BindList<VanishingPointObservation>(m, "VanishingPointList");

  py::class_<GroundPointObservation> ground_point(
      m, "GroundPointObservation",
      "A marker with a known ground position (X, Y) and its raw pixel.");
  ground_point.def(py::init([](const Eigen::Vector2d& ground, const Eigen::Vector2d& pixel) {
                     return GroundPointObservation{ground, pixel};
                   }),
                   py::arg("ground") = Eigen::Vector2d::Zero().eval(),
                   py::arg("pixel") = Eigen::Vector2d::Zero().eval());
  PointMember(ground_point, "ground", &GroundPointObservation::ground,
              "(X, Y) on the ground, m, a read-only (2,) array (a copy: assign a new one)");
  PointMember(ground_point, "pixel", &GroundPointObservation::pixel,
              "raw pixel, a read-only (2,) array (a copy: assign a new one)");
  BindList<GroundPointObservation>(m, "GroundPointList");

  py::class_<Frame> frame(m, "Frame", "One image's observations (dataset-format.md, 'frames').");
  frame
      .def(py::init([](std::string id, std::optional<double> time) {
             Frame f;
             f.id = std::move(id);
             f.time = time;
             return f;
           }),
           py::arg("id") = "", py::arg("time") = py::none())
      .def_readwrite("id", &Frame::id)
      .def_readwrite("time", &Frame::time, "s, or None")
      .def_readwrite("lateral", &Frame::lateral, "known lateral position in this frame, m")
      .def_readwrite("image", &Frame::image)
      .def_readwrite("rejected", &Frame::rejected)
      .def("__repr__", [](const Frame& f) {
        return "Frame(id=" + py::repr(py::str(f.id)).cast<std::string>() + ", " +
               std::to_string(f.lines.size()) + " lines" + (f.rejected ? ", rejected" : "") + ")";
      });
  Member(frame, "lines", &Frame::lines);
  Member(frame, "vanishing_points", &Frame::vanishing_points);
  Member(frame, "ground_points", &Frame::ground_points);
  Member(frame, "truth", &Frame::truth, "the true pose where simulated, or None");
  BindList<Frame>(m, "FrameList");

  py::class_<Checkerboard> checkerboard(
      m, "Checkerboard", "Views of a checkerboard on the ground, for the OpenCV baseline.");
  checkerboard.def(py::init<>())
      .def_readwrite("columns", &Checkerboard::columns)
      .def_readwrite("rows", &Checkerboard::rows)
      .def_readwrite("square", &Checkerboard::square)
      .def_readwrite("reference_view", &Checkerboard::reference_view)
      .def_property(
          "views",
          [](const Checkerboard& b) {
            py::list views;
            for (const auto& v : b.views) views.append(PointsToArray(v));
            return views;
          },
          [](Checkerboard& b, const py::iterable& views) {
            b.views.clear();
            for (const py::handle v : views) b.views.push_back(PointsFromArray(v, "views[]"));
          },
          "raw corners of each view, a list of (N, 2) arrays (a copy)");
  PointMember(checkerboard, "board_origin_on_ground", &Checkerboard::board_origin_on_ground,
              "m, a read-only (2,) array (a copy: assign a new one)");

  py::class_<Dataset> dataset(m, "Dataset", "Camera, line sets and frames (dataset-format.md).");
  Member(dataset, "camera", &Dataset::camera);
  Member(dataset, "line_sets", &Dataset::line_sets);
  Member(dataset, "frames", &Dataset::frames);
  Member(dataset, "checkerboard", &Dataset::checkerboard, "a Checkerboard, or None");
  dataset.def(py::init<>())
      .def_readwrite("camera_x", &Dataset::camera_x, "camera_position.x, m")
      .def("find_line_set", &Dataset::FindLineSet, py::return_value_policy::reference_internal,
           py::arg("name"), "The line set of that name, or None.")
      .def("check", &Dataset::Check, py::arg("source") = "<dataset>",
           "Every rule of dataset-format.md; raises InputError with the JSON path.")
      .def("__repr__", [](const Dataset& d) {
        return "Dataset(" + std::to_string(d.line_sets.size()) + " line sets, " +
               std::to_string(d.frames.size()) + " frames)";
      });
}

void BindResultTypes(py::module_& m) {
  py::class_<FrameResult> frame_result(m, "FrameResult",
                                       "One frame's answer (dataset-format.md, 'Result').");
  Member(frame_result, "pose", &FrameResult::pose);
  Member(frame_result, "pose_closed_form", &FrameResult::pose_closed_form);
  Member(frame_result, "sigma", &FrameResult::sigma, "1 sigma of each pose number, or None");
  frame_result.def(py::init<>())
      .def_readwrite("id", &FrameResult::id)
      .def_readwrite("ok", &FrameResult::ok)
      .def_readwrite("error", &FrameResult::error, "the reason, when not ok")
      .def_readwrite("rms_px", &FrameResult::rms_px)
      .def_readwrite("inliers", &FrameResult::inliers)
      .def_readwrite("warnings", &FrameResult::warnings)
      .def("__repr__", [](const FrameResult& f) {
        return "FrameResult(id=" + py::repr(py::str(f.id)).cast<std::string>() +
               (f.ok ? ", pose=" + PoseRepr(f.pose)
                     : ", error=" + py::repr(py::str(f.error)).cast<std::string>()) +
               ")";
      });
  BindList<FrameResult>(m, "FrameResultList");

  py::class_<ResultSummary>(
      m, "ResultSummary",
      "How many frames a result has, solved and failed, and the seconds it took.")
      .def(py::init<>())
      .def_readwrite("frames", &ResultSummary::frames)
      .def_readwrite("ok", &ResultSummary::ok)
      .def_readwrite("failed", &ResultSummary::failed)
      .def_readwrite("seconds", &ResultSummary::seconds);

  py::class_<Result::Intrinsics>(
      m, "ResultIntrinsics",
      "The intrinsics a refinement freed (fx, fy, cx, cy, pixels; the dataset's where held).")
      .def(py::init<>())
      .def_readwrite("fx", &Result::Intrinsics::fx)
      .def_readwrite("fy", &Result::Intrinsics::fy)
      .def_readwrite("cx", &Result::Intrinsics::cx)
      .def_readwrite("cy", &Result::Intrinsics::cy);

  py::class_<Result> result(m, "Result", "A solve's or a refinement's answer (dataset-format.md).");
  Member(result, "frames", &Result::frames);
  Member(result, "mount", &Result::mount);
  Member(result, "mount_sigma", &Result::mount_sigma);
  Member(result, "intrinsics", &Result::intrinsics);
  Member(result, "summary", &Result::summary);
  result.def(py::init<>())
      .def_readwrite("dataset", &Result::dataset)
      .def_readwrite("method", &Result::method)
      .def_readwrite("mount_unobservable", &Result::mount_unobservable)
      .def_readwrite("line_offsets", &Result::line_offsets)
      .def("update_counts", &Result::UpdateCounts)
      .def("check", &Result::Check, py::arg("source") = "<result>")
      .def("__repr__", [](const Result& r) {
        return "Result(method=" + py::repr(py::str(r.method)).cast<std::string>() + ", " +
               std::to_string(r.summary.ok) + " of " + std::to_string(r.summary.frames) +
               " frames" + (r.mount ? ", mount=" + PoseRepr(*r.mount) : "") + ")";
      });
}

void BindInputs(py::module_& m) {
  py::class_<Target> target(m, "Target",
                            "What to look for in images (dataset-format.md, 'Target'): line sets "
                            "with their markings, or a chessboard. Read with read_target.");
  Member(target, "mount_guess", &Target::mount_guess);
  target.def(py::init<>())
      .def_property_readonly("line_sets", &Target::DatasetLineSets,
                             "the line sets as a dataset has them (a copy)")
      .def_readwrite("camera_x", &Target::camera_x)
      .def_property_readonly("is_chessboard",
                             [](const Target& t) { return t.chessboard.has_value(); })
      .def("check", &Target::Check, py::arg("source") = "<target>");

  py::class_<Scenario> scenario(m, "Scenario",
                                "A simulated drive (datasets/README.md). Read with read_scenario "
                                "or scenario_from_json.");
  Member(scenario, "camera", &Scenario::camera);
  scenario.def_readwrite("name", &Scenario::name)
      .def_readwrite("seed", &Scenario::seed)
      .def_property(
          "frames", [](const Scenario& s) { return s.drive.frames; },
          [](Scenario& s, int frames) { s.drive.frames = frames; }, "drive.frames")
      .def("check", &Scenario::Check);
}

template <typename T>
void CopyableClass(py::module_& m, const char* name) {
  auto cls = py::reinterpret_borrow<py::class_<T>>(m.attr(name));
  Copyable<T>(cls);
}

}  // namespace

void BindTypes(py::module_& m) {
  BindPose(m);
  BindCamera(m);
  BindDatasetTypes(m);
  BindResultTypes(m);
  BindInputs(m);
  CopyableClass<CameraIntrinsics>(m, "Camera");
  CopyableClass<LineSet>(m, "LineSet");
  CopyableClass<LineObservation>(m, "LineObservation");
  CopyableClass<Frame>(m, "Frame");
  CopyableClass<Dataset>(m, "Dataset");
  CopyableClass<FrameResult>(m, "FrameResult");
  CopyableClass<Result>(m, "Result");
}

}  // namespace groundcal::python
