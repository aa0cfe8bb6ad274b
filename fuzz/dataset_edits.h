// The edits of the structure-aware dataset mutator (dataset_mutator.cc), on a dataset parsed
// as JSON. Each returns whether it changed the document.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <random>

namespace groundcal::fuzz {

using Json = nlohmann::ordered_json;
using Rng = std::mt19937_64;

// A uniform index in [0, n), n > 0; true once in `one_in`; a uniform number in [lo, hi).
inline std::size_t Pick(Rng& rng, std::size_t n) {
  return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
}
inline bool Chance(Rng& rng, int one_in) {
  return Pick(rng, static_cast<std::size_t>(one_in)) == 0;
}
inline double Uniform(Rng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// The parts of a dataset, or nullptr when the document does not have them in the expected shape
// (a non-empty array of frames, of lines; a line's points, every one an [i, j] pair).
Json* Frames(Json& doc);
Json* Lines(Json& frame);
Json* Points(Json& line);

bool PointCount(Rng& rng, Json& doc, std::size_t max_size);  // many or few points on a line
bool Coincident(Rng& rng, Json& doc);                        // points at one pixel, lines the same
bool Horizon(Rng& rng, Json& doc);                           // lines squeezed towards the horizon
bool OutsideImage(Rng& rng, Json& doc);                      // a frame's lines outside the image
bool FramesAndLines(Rng& rng, Json& doc);                    // duplicated, removed, swapped
bool Intrinsics(Rng& rng, Json& doc);  // focal, principal point, size, distortion
bool LineSets(Rng& rng, Json& doc);    // directions, offsets, sigmas
bool VanishingPointsAndLateral(Rng& rng, Json& doc);
bool GroundPoints(Rng& rng, Json& doc);  // situation e's six points
bool Times(Rng& rng, Json& doc);         // equal, tiny, huge steps; none
bool Noise(Rng& rng, Json& doc);         // noise of some size on a line
bool Config(Rng& rng, Json& doc);        // the solver options (x-fuzz-config)
bool Other(Rng& rng, Json& doc);         // any number at an extreme or nudged, and the rest

}  // namespace groundcal::fuzz
