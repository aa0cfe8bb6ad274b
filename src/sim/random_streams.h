// The seeded random streams of one simulation, internal to the simulation layer. Every random
// number derives from Scenario::seed: each part of the simulation (the road, the line offsets,
// the frames, the checkerboard's placement and its noise) draws from its own stream, so that
// switching one part on or off does not shift the numbers of the others. The draws are written
// out (random.h), so the same seed gives the same dataset on every platform.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "groundcal/pose.h"
#include "groundcal/random.h"

namespace groundcal::sim {

enum Stream : std::uint64_t {
  kRoadStream = 1,
  kOffsetStream = 2,
  kFrameStream = 3,
  kBoardPlacementStream = 4,
  kBoardNoiseStream = 5,
  kRenderNoiseStream = 6,    // groundcal render: the pixel noise (per frame, see render.cc)
  kRenderTextureStream = 7,  // groundcal render: the ground texture's lattice
};

// The seed of one stream of the scenario seed `seed`.
constexpr std::uint64_t StreamSeed(std::uint64_t seed, Stream stream) {
  return SplitMix64(SplitMix64(seed) ^
                    (0xD1B54A32D192ED03ull * static_cast<std::uint64_t>(stream)));
}

// One stream: uniform and normal numbers from a std::mt19937_64.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  // Uniform in [0, 1), from the top 53 bits.
  double Uniform() { return groundcal::Uniform(engine_); }
  double Uniform(double a, double b) { return a + (b - a) * Uniform(); }
  // Standard normal, Box-Muller (one value per two uniforms).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace groundcal::sim
