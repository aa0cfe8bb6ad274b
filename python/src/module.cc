// The extension `groundcal._groundcal`; the package's __init__.py re-exports it whole.
#include <cstring>

#include "bindings.h"
#include "groundcal/error.h"

namespace py = pybind11;

namespace {

// Raises `type` with the library's message. A message is bytes that may not be UTF-8 (a file's
// bytes quoted in it); Python's own decoding would then drop it whole (an empty message), so
// the bytes that are not UTF-8 are written as \xNN.
void Raise(const py::handle& type, const char* what) {
  PyObject* message =
      PyUnicode_DecodeUTF8(what, static_cast<Py_ssize_t>(std::strlen(what)), "backslashreplace");
  if (!message) {
    PyErr_Clear();
    message = PyUnicode_FromString("(a message that could not be decoded)");
  }
  PyErr_SetObject(type.ptr(), message);
  Py_XDECREF(message);
}

}  // namespace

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
      Raise(input_error, e.what());
    } catch (const groundcal::DegenerateError& e) {
      Raise(degenerate_error, e.what());
    } catch (const groundcal::Error& e) {
      Raise(error, e.what());
    }
  });

  groundcal::python::BindTypes(m);
  groundcal::python::BindFiles(m);
  groundcal::python::BindGeometry(m);
  groundcal::python::BindCalls(m);
  groundcal::python::BindOnline(m);
}
