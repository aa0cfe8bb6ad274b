// Seeded random streams shared by the simulator, the benchmarks and the tests: the same numbers
// on every platform and standard library (std::mt19937_64 is specified bit for bit; the
// standard's distributions are not, so the draws below are written out).
#pragma once

#include <cstdint>
#include <random>

namespace groundcal {

// splitmix64's finaliser: decorrelates the streams derived from one seed.
constexpr std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The seed of one part of a seeded experiment: every input through a full mixing step of its
// own, so that no two tuples that differ share a seed by arithmetic accident ((S, a) against
// (S + 1, a - 1), say).
constexpr std::uint64_t DeriveSeed(std::uint64_t base, std::uint64_t a, std::uint64_t b = 0,
                                   std::uint64_t c = 0) {
  std::uint64_t x = SplitMix64(base);
  x = SplitMix64(x ^ SplitMix64(a));
  x = SplitMix64(x ^ SplitMix64(b));
  x = SplitMix64(x ^ SplitMix64(c));
  return x;
}

// Uniform in [0, 1) from the top 53 bits.
inline double Uniform(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace groundcal
