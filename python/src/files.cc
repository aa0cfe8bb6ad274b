// The file formats (dataset-format.md): read_* and write_* of datasets, results, targets,
// cameras and scenarios, and the JSON texts of each (for a file already in memory). The
// writers are the command line's: whole numbers written to full precision, a file replaced whole
// (written to a temporary file, then renamed).
#include <sstream>
#include <string>

#include "bindings.h"
#include "groundcal/camera.h"
#include "groundcal/error.h"
#include "groundcal/export.h"
#include "groundcal/export_file.h"
#include "groundcal/output_file.h"
#include "groundcal/simulator.h"
#include "groundcal/target.h"

namespace groundcal::python {
namespace {

// A path given as str or os.PathLike.
std::string PathOf(const py::object& path) {
  return py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
}

template <typename T>
std::string Text(const T& value, void (*write)(const T&, std::ostream&)) {
  std::ostringstream out;
  write(value, out);
  return out.str();
}

template <typename T>
T FromText(const std::string& text, const std::string& source,
           T (*read)(std::istream&, const std::string&)) {
  std::istringstream in(text);
  return read(in, source);
}

}  // namespace

void BindFiles(py::module_& m) {
  using py::arg;
  const auto release = py::call_guard<py::gil_scoped_release>();

  m.def(
      "read_dataset",
      [](const py::object& path) {
        const std::string p = PathOf(path);
        py::gil_scoped_release unlocked;
        return ReadDatasetFile(p);
      },
      arg("path"),
      "Reads a dataset file and checks every rule of dataset-format.md; raises InputError "
      "'<file>: <JSON path>: <what>'.");
  m.def(
      "write_dataset",
      [](const Dataset& dataset, const py::object& path) {
        const std::string p = PathOf(path);
        py::gil_scoped_release unlocked;
        WriteDatasetFile(dataset, p);
      },
      arg("dataset"), arg("path"), "Writes a dataset file (full precision, replaced whole).");
  m.def(
      "dataset_from_json",
      [](const std::string& text, const std::string& source) {
        return FromText<Dataset>(text, source, &ReadDataset);
      },
      arg("text"), arg("source") = "<string>", release,
      "A dataset from its JSON text; `source` names it in messages.");
  m.def(
      "dataset_to_json", [](const Dataset& d) { return Text<Dataset>(d, &WriteDataset); },
      arg("dataset"), release, "The dataset's JSON text, as write_dataset writes it.");

  m.def(
      "read_result",
      [](const py::object& path) {
        const std::string p = PathOf(path);
        py::gil_scoped_release unlocked;
        return ReadResultFile(p);
      },
      arg("path"), "Reads a result file (of solve, refine, or an OpenCV baseline).");
  m.def(
      "write_result",
      [](const Result& result, const py::object& path) {
        const std::string p = PathOf(path);
        py::gil_scoped_release unlocked;
        WriteResultFile(result, p);
      },
      arg("result"), arg("path"), "Writes a result file (full precision, replaced whole).");
  m.def(
      "result_from_json",
      [](const std::string& text, const std::string& source) {
        return FromText<Result>(text, source, &ReadResult);
      },
      arg("text"), arg("source") = "<string>", release,
      "A result from its JSON text; `source` names it in messages.");
  m.def(
      "result_to_json", [](const Result& r) { return Text<Result>(r, &WriteResult); },
      arg("result"), release, "The result's JSON text, as write_result writes it.");

  m.def(
      "read_target",
      [](const py::object& path) {
        const std::string p = PathOf(path);
        py::gil_scoped_release unlocked;
        return ReadTargetFile(p);
      },
      arg("path"), "Reads a target file (dataset-format.md, 'Target').");
  m.def(
      "write_target",
      [](const Target& target, const py::object& path) {
        const std::string p = PathOf(path);
        py::gil_scoped_release unlocked;
        WriteTargetFile(target, p);
      },
      arg("target"), arg("path"), "Writes a target file (replaced whole).");
  m.def(
      "target_from_json",
      [](const std::string& text, const std::string& source) {
        return FromText<Target>(text, source, &ReadTarget);
      },
      arg("text"), arg("source") = "<string>", release,
      "A target from its JSON text; `source` names it in messages.");
  m.def(
      "target_to_json", [](const Target& t) { return Text<Target>(t, &WriteTarget); },
      arg("target"), release, "The target's JSON text, as write_target writes it.");

  m.def(
      "read_camera",
      [](const py::object& path) {
        const std::string p = PathOf(path);
        py::gil_scoped_release unlocked;
        return ReadCameraFile(p);
      },
      arg("path"),
      "Reads a camera file: OpenCV's calibration YAML/XML/JSON, ROS camera_info YAML or a "
      "dataset's camera object (told by the content).");

  m.def(
      "read_scenario",
      [](const py::object& path) {
        const std::string p = PathOf(path);
        py::gil_scoped_release unlocked;
        return ReadScenarioFile(p);
      },
      arg("path"), "Reads a scenario file (datasets/README.md).");
  m.def(
      "scenario_from_json",
      [](const std::string& text, const std::string& source) {
        return FromText<Scenario>(text, source, &ReadScenario);
      },
      arg("text"), arg("source") = "<string>", release,
      "A scenario from its JSON text; `source` names it in messages.");

  // groundcal export: the same texts, returned (and written when a path is given).
  m.def(
      "export",
      [](const Result& result, const std::string& format, const py::object& path,
         const std::string& frame, const std::optional<Eigen::Vector3d>& base_link,
         const std::optional<std::string>& camera_frame, double camera_x, bool allow_unobserved) {
        const ExportFormat f = ParseExportFormat(format);
        if (!ExportsPose(f)) {
          throw InputError("format: camera_info is the camera's intrinsics: groundcal.camera_info");
        }
        // As the command line: what the format does not use is refused, not ignored.
        if (!UsesRobotFrames(f) && (base_link || camera_frame)) {
          throw InputError(std::string(base_link ? "base_link" : "camera_frame") +
                           " applies to format ros or urdf, not to " + ExportFormatName(f));
        }
        RobotFrames frames;
        if (camera_frame) frames.camera = *camera_frame;
        if (base_link) frames.base_link_in_ground = *base_link;
        CheckFrameName(frames.camera, "camera_frame");
        frames.Check();
        const ExportedPose pose = SelectPose(result, frame, camera_x, "<result>");
        if (!allow_unobserved) CheckObservedForExport(pose, "allow_unobserved=True");
        const std::string text = ExportPoseText(f, pose, frames);
        if (!path.is_none()) WriteFileAtomically(PathOf(path), text);
        return text;
      },
      arg("result"), arg("format"), arg("path") = py::none(), py::kw_only(), arg("frame") = "",
      arg("base_link") = py::none(), arg("camera_frame") = py::none(), arg("camera_x") = 0.0,
      arg("allow_unobserved") = false,
      "The result's mount (or frame `frame`'s pose) as groundcal export writes it: format ros "
      "(base_link -> the camera's optical frame: TransformStamped YAML and the "
      "static_transform_publisher command), urdf (a fixed joint), opencv (cv::FileStorage YAML) "
      "or json. `base_link`: base_link's origin in the ground frame (ros, urdf; default 0, 0, 0); "
      "`camera_frame`: the optical frame (ros, urdf; default camera_optical_frame); `camera_x`: "
      "the "
      "camera's X where the pose has none (the dataset's camera_x). A mount with numbers held at "
      "their seed (mount_unobservable) raises InputError unless `allow_unobserved`. Written to "
      "`path` when given; the text is returned.");
  m.def(
      "camera_info",
      [](const CameraIntrinsics& camera, const std::string& camera_name, const py::object& path) {
        const std::string text = CameraInfoYaml(camera, camera_name);
        if (!path.is_none()) WriteFileAtomically(PathOf(path), text);
        return text;
      },
      arg("camera"), arg("camera_name") = "camera", arg("path") = py::none(),
      "The camera as ROS camera_info YAML (groundcal export --format camera_info), written to "
      "`path` when given; the text is returned.");
}

}  // namespace groundcal::python
