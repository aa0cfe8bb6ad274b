// The extension `groundcal._groundcal`; the package's __init__.py re-exports it whole.
#include "bindings.h"
#include "groundcal/error.h"

namespace py = pybind11;

PYBIND11_MODULE(_groundcal, m) {
  m.doc() =
      "groundcal: calibrate a camera against parallel ground lines (closed form, then Ceres).";
  m.attr("__version__") = GROUNDCAL_VERSION;

  // The library's errors, with its messages (JSON paths included): Error is the base of both.
  static py::exception<groundcal::Error> error(m, "Error", PyExc_RuntimeError);
  error.attr("__doc__") = "Base class of groundcal's errors.";
  static py::exception<groundcal::InputError> input_error(m, "InputError", error.ptr());
  input_error.attr("__doc__") =
      "A file, an argument or an option that breaks the documented format; the message names "
      "the place (a JSON path such as frames[3].lines[1].points[7], or an option).";
  static py::exception<groundcal::DegenerateError> degenerate_error(m, "DegenerateError",
                                                                    error.ptr());
  degenerate_error.attr("__doc__") = "Geometry that cannot give an answer; the message says why.";
  // The most derived first: a translator catches derived types too.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const groundcal::InputError& e) {
      input_error(e.what());
    } catch (const groundcal::DegenerateError& e) {
      degenerate_error(e.what());
    } catch (const groundcal::Error& e) {
      error(e.what());
    }
  });

  groundcal::python::BindTypes(m);
  groundcal::python::BindFiles(m);
  groundcal::python::BindGeometry(m);
  groundcal::python::BindCalls(m);
  groundcal::python::BindOnline(m);
}
