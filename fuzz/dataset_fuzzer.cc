// Fuzz harness: the dataset reader (ReadDataset from a string stream). A dataset it accepts must
// hold finite numbers only and must write and read back to the same bytes.
#include <cstddef>
#include <cstdint>
#include <sstream>

#include "fuzz_common.h"
#include "groundcal/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace groundcal;
  fuzz::ExpectOnlyGroundcalErrors("ReadDataset", [&] {
    std::istringstream in(fuzz::AsText(data, size));
    const Dataset dataset = ReadDataset(in, "input");
    fuzz::CheckDatasetNumbers(dataset, "ReadDataset");
    fuzz::CheckDatasetRoundTrip(dataset, "dataset");
  });
  return 0;
}
