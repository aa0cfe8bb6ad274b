// The file formats (dataset-format.md): read_* and write_* of datasets, results, targets,
// cameras and scenarios, and the JSON texts of each (for a file already in memory). The
// writers are the command line's: whole numbers written to full precision, a file replaced whole
// (written to a temporary file, then renamed).
#include <sstream>
#include <string>

#include "bindings.h"
#include "groundcal/camera.h"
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
}

}  // namespace groundcal::python
