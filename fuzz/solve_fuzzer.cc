// Fuzz harness: the solve path. A dataset the reader accepts goes through SolveDataset (the
// closed form) and a short Refine (Ceres); each result must hold finite numbers only, have one
// frame per dataset frame with counts that agree, and write and read back to the same bytes.
//
// Which options a run uses is a number `config` (bits below): the value of a top-level
// `"x-fuzz-config": N` key when the input has one (the structure-aware mutator sets it, and a
// saved crash then says which options it ran with), otherwise a hash of the input.
// Refine runs at most kMaxIterations iterations, so that one run stays well under a second.
//
// The same source builds two fuzzers: solve_fuzzer (libFuzzer's byte mutations and the
// dictionary) and solve_structured_fuzzer (with dataset_mutator.cc).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "fuzz_common.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/refine.h"
#include "solve_config.h"

namespace {

using namespace groundcal;

// How far the inputs of this process got, written at exit ("groundcal fuzz stats: ...") to
// stderr, or appended to the file $GROUNDCAL_FUZZ_STATS when it is set (scripts/fuzz sums the
// lines of libFuzzer's fork-mode children there), so that a run can say how many datasets
// went through the solvers, not only how many inputs.
struct Counts {
  long inputs = 0;    // LLVMFuzzerTestOneInput calls
  long datasets = 0;  // read as a dataset: SolveDataset ran
  long solved = 0;    // SolveDataset returned a result
  long refined = 0;   // Refine returned a result
  ~Counts() {
    const char* path = std::getenv("GROUNDCAL_FUZZ_STATS");
    std::FILE* out = path != nullptr ? std::fopen(path, "a") : nullptr;
    std::fprintf(out != nullptr ? out : stderr,
                 "groundcal fuzz stats: %ld inputs, %ld datasets through SolveDataset and "
                 "Refine, %ld solved, %ld refined\n",
                 inputs, datasets, solved, refined);
    if (out != nullptr) std::fclose(out);
  }
};
Counts counts;

void CheckSolveResult(const Dataset& dataset, const Result& result, const std::string& stage) {
  fuzz::CheckResultNumbers(result, stage);
  fuzz::CheckResultCounts(result, stage);
  if (result.frames.size() != dataset.frames.size()) {
    fuzz::Fail(stage + ": " + std::to_string(result.frames.size()) + " frames in the result, " +
               std::to_string(dataset.frames.size()) + " in the dataset");
  }
  for (std::size_t k = 0; k < result.frames.size(); ++k) {
    if (result.frames[k].id != dataset.frames[k].id) {
      fuzz::Fail(stage + ": frames[" + std::to_string(k) + "] is \"" + result.frames[k].id +
                 "\" in the result, \"" + dataset.frames[k].id + "\" in the dataset");
    }
  }
  fuzz::CheckResultRoundTrip(result, stage);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::QuietLogging();  // for the replay driver, which has no LLVMFuzzerInitialize call
  ++counts.inputs;
  const std::string text = fuzz::AsText(data, size);
  Dataset dataset;
  bool read = false;
  fuzz::ExpectOnlyGroundcalErrors("ReadDataset", [&] {
    std::istringstream in(text);
    dataset = ReadDataset(in, "input");
    read = true;
  });
  if (!read) return 0;
  ++counts.datasets;
  const fuzz::SolveConfig config = fuzz::SolveConfigOf(text);

  fuzz::ExpectOnlyGroundcalErrors("SolveDataset", [&] {
    CheckSolveResult(dataset, SolveDataset(dataset, config.closed_form, "input"), "SolveDataset");
    ++counts.solved;
  });
  fuzz::ExpectOnlyGroundcalErrors("Refine", [&] {
    CheckSolveResult(dataset, Refine(dataset, config.refine, "input"), "Refine");
    ++counts.refined;
  });
  return 0;
}
