// Structure-aware mutation of datasets for solve_structured_fuzzer (fuzz/README.md).
//
// An input that parses as a JSON object is changed as a dataset: one to three of the edits
// below, then written back as compact JSON. The edits mostly keep the file valid, so that
// most mutants reach the solvers, and aim at what is hard for them: extreme but finite
// numbers, huge and tiny point counts, coincident points, lines squeezed to the horizon, frames
// whose lines all lie outside the image, duplicated and removed frames and lines, intrinsics
// and distortion at their extremes, nearly equal offsets, vanishing points far away, times with
// huge or tiny gaps, and the solver configuration (`x-fuzz-config`, solve_config.h).
// Anything that does not parse (or nests deeper than the readers allow) gets libFuzzer's byte
// mutations instead.
//
// A mutant that the dataset reader refuses tests only the reader (which the dataset harness
// fuzzes on its own), so up to kAttempts sets of edits are tried on the input until one gives
// a dataset that reads; the last is returned when none does. Reading costs a small part of a
// run of the solvers, and about three mutants in four reach them instead of one in three.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "dataset_edits.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

using namespace groundcal::fuzz;  // the edits (dataset_edits.h)

namespace {

constexpr int kMaxDepth = 60;  // below the readers' limit (64), and the parser's stack is safe
constexpr int kAttempts = 4;   // sets of edits tried for a mutant that reads as a dataset

// The deepest nesting of brackets outside strings.
int Depth(const std::uint8_t* data, std::size_t size) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (std::size_t k = 0; k < size; ++k) {
    const char c = static_cast<char>(data[k]);
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

using Edit = bool (*)(Rng&, Json&);

// Whether the dataset reader accepts `text`.
bool ReadsAsDataset(const std::string& text) {
  try {
    std::istringstream in(text);
    groundcal::ReadDataset(in, "mutant");
    return true;
  } catch (const groundcal::Error&) {
    return false;
  }
}

// One to three edits on `doc`; whether any changed it.
bool ApplyEdits(Rng& rng, Json& doc, std::size_t max_size) {
  static constexpr Edit kEdits[] = {Coincident,
                                    Horizon,
                                    OutsideImage,
                                    FramesAndLines,
                                    Intrinsics,
                                    LineSets,
                                    VanishingPointsAndLateral,
                                    GroundPoints,
                                    Times,
                                    Noise,
                                    Config,
                                    Other};
  const std::size_t edits = 1 + Pick(rng, 3);
  bool changed = false;
  for (std::size_t k = 0; k < edits; ++k) {
    const std::size_t which = Pick(rng, std::size(kEdits) + 2);
    if (which >= std::size(kEdits)) {
      changed |= PointCount(rng, doc, max_size);
    } else {
      changed |= kEdits[which](rng, doc);
    }
  }
  return changed;
}

std::size_t ByteMutate(std::uint8_t* data, std::size_t size, std::size_t max_size) {
  return LLVMFuzzerMutate(data, size, max_size);
}

}  // namespace

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size,
                                               std::size_t max_size, unsigned int seed) {
  Rng rng(seed);
  if (size == 0 || Depth(data, size) > kMaxDepth || Chance(rng, 16)) {
    return ByteMutate(data, size, max_size);
  }
  const Json original = Json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (original.is_discarded() || !original.is_object()) return ByteMutate(data, size, max_size);

  std::string text;
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    Json doc = original;
    if (!ApplyEdits(rng, doc, max_size)) continue;
    std::string mutant = doc.dump();
    if (mutant.size() > max_size) continue;
    text = std::move(mutant);
    if (ReadsAsDataset(text)) break;
  }
  if (text.empty()) return ByteMutate(data, size, max_size);
  std::memcpy(data, text.data(), text.size());
  // Now and then a few byte mutations on top, for what the edits cannot make.
  if (Chance(rng, 10)) return ByteMutate(data, text.size(), max_size);
  return text.size();
}

// Frames of two datasets in one: the first's camera and line sets, the first half of its frames
// and the second half of the other's, their lines renamed to the first's sets where needed.
extern "C" std::size_t LLVMFuzzerCustomCrossOver(const std::uint8_t* data1, std::size_t size1,
                                                 const std::uint8_t* data2, std::size_t size2,
                                                 std::uint8_t* out, std::size_t max_out_size,
                                                 unsigned int seed) {
  Rng rng(seed);
  if (Depth(data1, size1) > kMaxDepth || Depth(data2, size2) > kMaxDepth) return 0;
  Json a = Json::parse(data1, data1 + size1, nullptr, false);
  Json b = Json::parse(data2, data2 + size2, nullptr, false);
  if (a.is_discarded() || b.is_discarded() || !a.is_object() || !b.is_object()) return 0;
  Json* fa = Frames(a);
  Json* fb = Frames(b);
  if (fa == nullptr || fb == nullptr || !a.contains("line_sets") || !a["line_sets"].is_array() ||
      a["line_sets"].empty()) {
    return 0;
  }
  std::vector<std::pair<std::string, std::size_t>> sets;  // name, offsets
  for (const Json& set : a["line_sets"]) {
    if (set.is_object() && set.contains("name") && set["name"].is_string() &&
        set.contains("offsets") && set["offsets"].is_array()) {
      sets.emplace_back(set["name"].get<std::string>(), set["offsets"].size());
    }
  }
  if (sets.empty()) return 0;
  Json frames = Json::array();
  for (std::size_t k = 0; k < (fa->size() + 1) / 2; ++k) frames.push_back((*fa)[k]);
  for (std::size_t k = fb->size() / 2; k < fb->size(); ++k) {
    Json frame = (*fb)[k];
    if (!frame.is_object()) continue;
    frame["id"] = "x" + std::to_string(k) + "_" + std::to_string(rng() % 1000);
    frame.erase("time");
    frame.erase("vanishing_points");
    if (Json* lines = Lines(frame)) {
      for (Json& line : *lines) {
        if (!line.is_object()) continue;
        const auto& [name, count] = sets[Pick(rng, sets.size())];
        line["set"] = name;
        if (line.contains("index") && line["index"].is_number_integer() && count > 0) {
          line["index"] = static_cast<std::int64_t>(
              static_cast<std::uint64_t>(line["index"].get<std::int64_t>()) % count);
        }
      }
    }
    frames.push_back(std::move(frame));
  }
  for (Json& frame : frames) {
    if (frame.is_object()) frame.erase("time");
  }
  a["frames"] = std::move(frames);
  const std::string text = a.dump();
  if (text.size() > max_out_size) return 0;
  std::memcpy(out, text.data(), text.size());
  return text.size();
}
