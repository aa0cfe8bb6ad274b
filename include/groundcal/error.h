// Exceptions thrown by the library. Library code never aborts the process: it throws one of
// these, and the front ends turn them into messages and exit codes.
#pragma once

#include <stdexcept>
#include <string>

namespace groundcal {

// Base class of every error the library throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file or option that breaks the documented format. The message names the place (a JSON path
// such as `frames[3].lines[1].points[7]`, or a flag) and what is wrong there.
class InputError : public Error {
 public:
  using Error::Error;
};

// Geometry that cannot give an answer (parallel lines, equal offsets, no valid candidate...).
// The message says why; the frame-level solvers turn it into a per-frame error.
class DegenerateError : public Error {
 public:
  using Error::Error;
};

}  // namespace groundcal
