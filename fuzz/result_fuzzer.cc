// Fuzz harness: the result reader (ReadResult from a string stream). A result it accepts must
// hold finite numbers only and must write and read back to the same bytes.
#include <cstddef>
#include <cstdint>
#include <sstream>

#include "fuzz_common.h"
#include "groundcal/result.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace groundcal;
  fuzz::ExpectOnlyGroundcalErrors("ReadResult", [&] {
    std::istringstream in(fuzz::AsText(data, size));
    const Result result = ReadResult(in, "input");
    fuzz::CheckResultNumbers(result, "ReadResult");
    fuzz::CheckResultRoundTrip(result, "result");
  });
  return 0;
}
