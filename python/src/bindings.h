// The Python module's pieces (python/src): every translation unit includes this first, so that
// all of them see the same opaque lists (a frame list is the dataset's own vector, not a copy:
// `dataset.frames[0].id = "a"` changes the dataset).
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "groundcal/dataset.h"
#include "groundcal/result.h"

PYBIND11_MAKE_OPAQUE(std::vector<groundcal::LineSet>);
PYBIND11_MAKE_OPAQUE(std::vector<groundcal::Frame>);
PYBIND11_MAKE_OPAQUE(std::vector<groundcal::LineObservation>);
PYBIND11_MAKE_OPAQUE(std::vector<groundcal::VanishingPointObservation>);
PYBIND11_MAKE_OPAQUE(std::vector<groundcal::GroundPointObservation>);
PYBIND11_MAKE_OPAQUE(std::vector<groundcal::FrameResult>);

namespace groundcal::python {

namespace py = pybind11;

// Pixels or ground points as a NumPy array of shape (N, 2), float64 (a copy).
py::array_t<double> PointsToArray(const std::vector<Eigen::Vector2d>& points);
// An array-like of shape (N, 2) (or an empty one) as points; InputError "<what>: ..." otherwise.
std::vector<Eigen::Vector2d> PointsFromArray(const py::handle& points, const char* what);

// A prior's sigma as the command line takes it: a number, or None / "none" / "inf" (no prior,
// kNoPrior); InputError naming `name` otherwise. And the Python default of a sigma.
double PriorSigma(const py::handle& value, const std::string& name);
py::object PriorSigmaDefault(double sigma);

// The classes: GroundPose, Camera, the dataset's and the result's types, Target, Scenario.
void BindTypes(py::module_& m);
// The files: read_*/write_* and their JSON-text forms.
void BindFiles(py::module_& m);
// The geometry: the transforms, projection and (un)distortion of pixels.
void BindGeometry(py::module_& m);
// The work: solve, refine, simulate, detect, calibrate.
void BindCalls(py::module_& m);
// The online calibrator (groundcal track).
void BindOnline(py::module_& m);

}  // namespace groundcal::python
