// What every groundcal fuzz harness shares: the one rule for exceptions, the checks on what the
// library writes, and a quiet glog. See fuzz/README.md.
//
// The harnesses' rules (a violation aborts, so that libFuzzer, or the replay test, reports it):
//  - the only exception a reader or a solver may throw is groundcal::Error (or a subclass);
//    anything else (std::out_of_range, cv::Exception, std::bad_alloc, ...) is a bug;
//  - every number of a result or a dataset that the library hands back is finite;
//  - what the library wrote, it reads back, and writing that again gives the same bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "groundcal/dataset.h"
#include "groundcal/result.h"

namespace groundcal::fuzz {

// Prints "groundcal fuzz: <what>" to stderr and aborts.
[[noreturn]] void Fail(const std::string& what);

// Runs `body`; returns normally when it returns or throws groundcal::Error, and Fail()s (naming
// the exception's type and message, and `stage`) on any other exception.
void ExpectOnlyGroundcalErrors(const char* stage, const std::function<void()>& body);

// Fail()s unless every number in `result` is finite.
void CheckResultNumbers(const Result& result, const std::string& stage);
// Fail()s unless the summary's counts agree with the frames.
void CheckResultCounts(const Result& result, const std::string& stage);
// Fail()s unless every number in `dataset` is finite.
void CheckDatasetNumbers(const Dataset& dataset, const std::string& stage);

// Writes `result`, reads the text back and writes that again: Fail()s when the writer throws,
// when the reader refuses what the writer wrote, or when the two texts differ. Returns the text.
std::string CheckResultRoundTrip(const Result& result, const std::string& stage);
// The same for a dataset.
std::string CheckDatasetRoundTrip(const Dataset& dataset, const std::string& stage);

// Writes the input to the file `name` in a folder of this process (under /dev/shm when there is
// one: no disk traffic; removed at exit), for the readers that take a path; returns its path.
std::string WriteScratchFile(const std::string& name, const std::uint8_t* data, std::size_t size);

// glog to stderr, everything below FATAL off (the solvers' warnings and errors would flood the
// output).
void QuietLogging();

// The input as text.
inline std::string AsText(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace groundcal::fuzz
