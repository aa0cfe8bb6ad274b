// The last catch of the command line: whatever a verb throws becomes a message on stderr and an
// exit code, never std::terminate. Header-only so that tests/cli_guard_test.cc runs it on verbs
// made to throw.
#pragma once

#include <exception>
#include <functional>
#include <new>
#include <ostream>
#include <string>

#include "groundcal/error.h"

namespace groundcal::cli {

constexpr int kExitOk = 0;
constexpr int kExitFramesFailed = 1;   // the run went through, some frames could not be solved
constexpr int kExitBadInput = 2;       // usage, flags or an input file (groundcal::Error)
constexpr int kExitInternalError = 3;  // anything else: a bug, or the system (out of memory)

// Returns run()'s exit code, or: for a groundcal::Error (InputError, DegenerateError, ...),
// "groundcal VERB: WHAT" and kExitBadInput; for any other exception, "groundcal VERB: internal
// error: WHAT" and kExitInternalError.
inline int RunGuarded(const std::string& verb, const std::function<int()>& run, std::ostream& err) {
  const std::string prefix = verb.empty() ? "groundcal: " : "groundcal " + verb + ": ";
  try {
    return run();
  } catch (const Error& e) {
    err << prefix << e.what() << '\n';
    return kExitBadInput;
  } catch (const std::bad_alloc& e) {
    err << prefix << "internal error: out of memory (" << e.what() << ")\n";
  } catch (const std::exception& e) {
    err << prefix << "internal error: " << e.what() << '\n';
  } catch (...) {
    err << prefix << "internal error: an exception that is not a std::exception\n";
  }
  return kExitInternalError;
}

}  // namespace groundcal::cli
