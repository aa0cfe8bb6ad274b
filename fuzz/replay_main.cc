// A main for a fuzz harness outside libFuzzer: runs LLVMFuzzerTestOneInput over files and
// folders (recursively, in name order), so that the normal build (and its sanitizer pass)
// replays the saved crashes of tests/data/fuzz/ and a few seeds in every ctest run.
//
//   fuzz_<harness>_replay [--max-seconds=T] [--mutate=N] [--seed=S] FILE_OR_FOLDER...
//
// --max-seconds  fail (exit 1) when any one input takes longer than T seconds
// --mutate       when the harness has a custom mutator (solve_structured), also run N mutants
//                of each input through it (a chain from the input, restarted every 8 steps),
//                with the seed S (default 1); the byte mutations that the mutator falls back
//                on are a simple stand-in for libFuzzer's. Each mutant is written to
//                ./fuzz-last-mutant before it runs, so that the one that aborted is kept, and
//                one that took too long is copied to ./fuzz-slow-mutant-<run>
// A harness that finds a problem aborts; the exit code is 0 when every input ran through.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);
extern "C" __attribute__((weak)) std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data,
                                                                     std::size_t size,
                                                                     std::size_t max_size,
                                                                     unsigned int seed);

namespace {

std::mt19937_64 byte_rng(1);

}  // namespace

// libFuzzer's byte mutator, which a custom mutator may call: here a few random byte changes,
// insertions and deletions.
extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size,
                                        std::size_t max_size) {
  const int changes = 1 + static_cast<int>(byte_rng() % 4);
  for (int k = 0; k < changes; ++k) {
    const std::size_t at = size == 0 ? 0 : byte_rng() % size;
    switch (byte_rng() % 3) {
      case 0:
        if (size > 0) data[at] = static_cast<std::uint8_t>(byte_rng());
        break;
      case 1:
        if (size < max_size) {
          std::copy_backward(data + at, data + size, data + size + 1);
          data[at] = static_cast<std::uint8_t>(byte_rng());
          ++size;
        }
        break;
      default:
        if (size > 0) {
          std::copy(data + at + 1, data + size, data + at);
          --size;
        }
    }
  }
  return size;
}

namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in),
                                   std::istreambuf_iterator<char>());
}

void AddInputs(const fs::path& path, std::vector<fs::path>* inputs) {
  if (fs::is_directory(path)) {
    std::vector<fs::path> found;
    for (const auto& entry : fs::recursive_directory_iterator(path)) {
      if (entry.is_regular_file() && entry.path().filename().string()[0] != '.') {
        found.push_back(entry.path());
      }
    }
    std::sort(found.begin(), found.end());
    inputs->insert(inputs->end(), found.begin(), found.end());
  } else if (fs::is_regular_file(path)) {
    inputs->push_back(path);
  } else {
    std::fprintf(stderr, "replay: %s: no such file or folder\n", path.c_str());
    std::exit(2);
  }
}

}  // namespace

int main(int argc, char** argv) {
  double max_seconds = 0.0;
  long mutants = 0;
  unsigned seed = 1;
  std::vector<fs::path> inputs;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    if (arg.rfind("--max-seconds=", 0) == 0) {
      max_seconds = std::atof(arg.c_str() + 14);
    } else if (arg.rfind("--mutate=", 0) == 0) {
      mutants = std::atol(arg.c_str() + 9);
    } else if (arg.rfind("--seed=", 0) == 0) {
      seed = static_cast<unsigned>(std::atol(arg.c_str() + 7));
    } else if (arg.rfind("--", 0) == 0) {
      std::fprintf(stderr, "replay: unknown option %s\n", arg.c_str());
      return 2;
    } else {
      AddInputs(arg, &inputs);
    }
  }
  if (inputs.empty()) {
    std::fprintf(stderr, "usage: %s [--max-seconds=T] [--mutate=N] [--seed=S] FILE_OR_FOLDER...\n",
                 argv[0]);
    return 2;
  }
  if (mutants > 0 && LLVMFuzzerCustomMutator == nullptr) {
    std::fprintf(stderr, "replay: --mutate needs a harness with a custom mutator\n");
    return 2;
  }
  if (LLVMFuzzerInitialize != nullptr) LLVMFuzzerInitialize(&argc, &argv);
  byte_rng.seed(seed);

  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  double slowest = 0.0;
  std::string slowest_name;
  long runs = 0;
  bool too_slow = false;
  // Returns false when the input took longer than the limit.
  auto run = [&](const std::vector<std::uint8_t>& bytes, std::size_t size,
                 const std::string& name) {
    // A copy of exactly `size` bytes, so that AddressSanitizer sees a read past the input.
    const std::vector<std::uint8_t> input(bytes.begin(), bytes.begin() + size);
    const Clock::time_point t0 = Clock::now();
    LLVMFuzzerTestOneInput(input.data(), input.size());
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    ++runs;
    if (seconds > slowest) {
      slowest = seconds;
      slowest_name = name;
    }
    if (max_seconds > 0.0 && seconds > max_seconds) {
      std::fprintf(stderr, "replay: %s took %.3f s (limit %.3f s)\n", name.c_str(), seconds,
                   max_seconds);
      too_slow = true;
      return false;
    }
    return true;
  };

  for (const fs::path& path : inputs) {
    const std::vector<std::uint8_t> original = ReadAll(path);
    run(original, original.size(), path.string());
    if (mutants <= 0) continue;
    const std::size_t max_size = std::max<std::size_t>(4 * original.size(), 1 << 17);
    std::vector<std::uint8_t> buffer(max_size);
    std::size_t size = 0;
    for (long m = 0; m < mutants; ++m) {
      if (m % 8 == 0) {
        std::copy(original.begin(), original.end(), buffer.begin());
        size = original.size();
      }
      const unsigned mutant_seed = seed * 1000003u + static_cast<unsigned>(runs);
      size = LLVMFuzzerCustomMutator(buffer.data(), size, max_size, mutant_seed);
      // Saved before it runs: when the harness aborts, this file is the input that did it.
      std::ofstream("fuzz-last-mutant", std::ios::binary)
          .write(reinterpret_cast<const char*>(buffer.data()), static_cast<std::streamsize>(size));
      const std::string name = "fuzz-slow-mutant-" + std::to_string(runs);
      if (!run(buffer, size,
               path.string() + " mutant " + std::to_string(m) + " (seed " +
                   std::to_string(mutant_seed) + ")")) {
        fs::copy_file("fuzz-last-mutant", name, fs::copy_options::overwrite_existing);
        std::fprintf(stderr, "replay: the mutant is saved as %s\n", name.c_str());
      }
    }
  }
  const double total = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("replayed %ld inputs in %.2f s; slowest %.3f s: %s\n", runs, total, slowest,
              slowest_name.c_str());
  return too_slow ? 1 : 0;
}
