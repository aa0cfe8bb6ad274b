// Tests of the road profiles (road.h): the ISO 8608 profile against its PSD, the independence
// of the two tracks, the surface between them, and the checks of RoadOptions.
#include "groundcal/road.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "groundcal/error.h"

namespace groundcal {
namespace {

double Rms(const std::vector<double>& values) {
  double sum = 0.0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / static_cast<double>(values.size()));
}

double Mean(const std::vector<double>& values) {
  double sum = 0.0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

TEST(RoadTest, IsoProfileRmsMatchesThePsd) {
  RoadOptions options;
  options.type = RoadType::kIso8608;
  options.iso_class = 'C';
  const RoadProfile road = RoadProfile::Make(options, 42);
  const double expected = Iso8608Rms('C', 0.011, 2.83);
  // Class C over 0.011..2.83 cycles/m: sqrt(256e-6 * 0.01 * (1/0.011 - 1/2.83)) = 15.2 mm.
  EXPECT_NEAR(expected, 0.015225, 1e-5);
  for (const Track track : {Track::kLeft, Track::kRight}) {
    // The harmonic amplitudes integrate the PSD bin by bin, exactly.
    EXPECT_NEAR(road.TheoreticalRms(track), expected, 1e-12 * expected);
    // Sampled over one full period at M > 2 k_max equidistant points, the harmonics are
    // orthogonal (discrete orthogonality of sines and cosines), so the mean of z^2 is exactly
    // sum A^2 / 2: only rounding separates the measured RMS from the PSD's integral.
    const int samples = 8192;
    ASSERT_GT(samples, 2 * static_cast<int>(std::ceil(2.83 * options.length)));
    std::vector<double> z;
    for (int j = 0; j < samples; ++j) {
      z.push_back(road.Elevation(track, options.length * j / samples));
    }
    EXPECT_NEAR(Rms(z), expected, 1e-9 * expected);
    EXPECT_NEAR(Mean(z), 0.0, 1e-12);
  }
}

TEST(RoadTest, TracksAreIndependentAndTheProfileRepeats) {
  RoadOptions options;
  options.type = RoadType::kIso8608;
  const RoadProfile road = RoadProfile::Make(options, 7);
  const int samples = 8192;
  double left_right = 0.0, left_left = 0.0, right_right = 0.0;
  for (int j = 0; j < samples; ++j) {
    const double x = options.length * j / samples;
    const double l = road.Elevation(Track::kLeft, x), r = road.Elevation(Track::kRight, x);
    left_right += l * r;
    left_left += l * l;
    right_right += r * r;
  }
  // Over a period the correlation is sum_k w_k cos(phi_Lk - phi_Rk) with w_k = A_k^2/(2 sigma^2)
  // and independent phases: zero mean, variance sum w_k^2 / 2 ~ dn / (6 n_min) = 0.015 here
  // (w_k ~ n_min dn / n_k^2), i.e. a standard deviation of 0.12. 0.5 is four of those.
  EXPECT_LT(std::abs(left_right / std::sqrt(left_left * right_right)), 0.5);
  // The profile repeats after `length`.
  EXPECT_NEAR(road.Elevation(Track::kLeft, 123.4), road.Elevation(Track::kLeft, 1123.4), 1e-12);
  // The road surface: linear across between the tracks, constant outside.
  const double track = 1.6, x = 55.5;
  const double zl = road.Elevation(Track::kLeft, x), zr = road.Elevation(Track::kRight, x);
  EXPECT_DOUBLE_EQ(SurfaceElevation(road, track, x, 0.8), zl);
  EXPECT_DOUBLE_EQ(SurfaceElevation(road, track, x, -0.8), zr);
  EXPECT_NEAR(SurfaceElevation(road, track, x, 0.0), 0.5 * (zl + zr), 1e-15);
  EXPECT_DOUBLE_EQ(SurfaceElevation(road, track, x, 5.0), zl);
  EXPECT_DOUBLE_EQ(SurfaceElevation(road, track, x, -5.0), zr);
}

// The grid that makes Elevation constant-time (road.h): exact at its points, and between them
// within the cubic Hermite bound of the exact harmonic sum, for the default profile and one 100
// times as long (a 100 km drive's, 283 000 harmonics).
TEST(RoadTest, TheGridFollowsTheHarmonicSum) {
  for (const double length : {1000.0, 100000.0}) {
    RoadOptions options;
    options.type = RoadType::kIso8608;
    options.length = length;
    const RoadProfile road = RoadProfile::Make(options, 3);
    const double h = length / road.GridPoints();
    EXPECT_LE(h, 1.0 / (8.0 * 2.83));
    const double rms = road.TheoreticalRms(Track::kLeft);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> where(0.0, length);
    double at_points = 0.0, between = 0.0;
    const int checks = length > 1000.0 ? 40 : 400;  // the exact sum costs its 283 000 terms
    for (int i = 0; i < checks; ++i) {
      const double x = where(rng);
      const double grid_x = h * std::floor(x / h);
      for (const Track track : {Track::kLeft, Track::kRight}) {
        at_points = std::max(at_points, std::abs(road.Elevation(track, grid_x) -
                                                 road.ExactElevation(track, grid_x)));
        between =
            std::max(between, std::abs(road.Elevation(track, x) - road.ExactElevation(track, x)));
      }
    }
    // At the grid's points both are the same sum, to rounding (the exact sum's own grows with
    // its terms: 1e-11 m for 283 000).
    EXPECT_LT(at_points, 1e-8 * rms) << length;
    // Each harmonic A sin(w x) is interpolated within A (w h)^4 / 384; the sum of that bound
    // over the ISO 8608 spectrum (A ~ 1/n) is dominated by the top of the band.
    double bound = 0.0;
    for (double n = 0.011; n < 2.83; n += 1.0 / length) {
      const double amplitude = std::sqrt(2.0 * Iso8608Psd('C', n) / length);
      bound += amplitude * std::pow(2.0 * 3.14159265358979 * n * h, 4) / 384.0;
    }
    EXPECT_LT(between, bound) << length;
    std::printf(
        "road of %.0f m: grid %d points (%.4f m), largest error %.3g m = %.3g of the RMS "
        "(bound %.3g m)\n",
        length, road.GridPoints(), h, between, between / rms, bound);
  }
}

TEST(RoadTest, CheckNamesTheScenarioKey) {
  struct Case {
    RoadOptions options;
    std::string expected;  // the message
  };
  std::vector<Case> cases(6);
  cases[0].options.type = RoadType::kSinusoids;
  cases[0].expected = "road.sinusoids: needs at least one sinusoid";
  cases[1].options.type = RoadType::kSinusoids;
  cases[1].options.sinusoids = {Sinusoid{0.01, 3.0, 0.0, TrackSelection::kBoth},
                                Sinusoid{0.01, 0.0, 0.0, TrackSelection::kLeft}};
  cases[1].expected = "road.sinusoids[1].wavelength: must be a finite number > 0, got 0";
  cases[2].options.type = RoadType::kSinusoids;
  cases[2].options.sinusoids = {
      Sinusoid{0.01, 3.0, std::numeric_limits<double>::quiet_NaN(), TrackSelection::kBoth}};
  cases[2].expected = "road.sinusoids[0].phase_deg: must be finite, got nan";
  cases[3].options.type = RoadType::kIso8608;
  cases[3].options.iso_class = 'I';
  cases[3].expected = "road.class: must be one of A, B, C, D, E, F, G, H, got \"I\"";
  cases[4].options.type = RoadType::kIso8608;
  cases[4].options.length = 10.0;
  cases[4].expected = "road.length: must be at least 1 / band min";
  // 100 000 harmonics, but at 200 cycles/m: a grid of 2^28 points (4 GiB), refused.
  cases[5].options.type = RoadType::kIso8608;
  cases[5].options.band_min = 200.0;
  cases[5].options.band_max = 201.0;
  cases[5].options.length = 1e5;
  cases[5].expected =
      "road.length: with band max 201.0 cycles/m needs a profile grid of more than "
      "2^24 points";
  for (const Case& c : cases) {
    try {
      c.options.Check();
      ADD_FAILURE() << "accepted, expected: " << c.expected;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(c.expected, 0), 0u) << e.what();
    }
  }
  RoadOptions flat;
  EXPECT_NO_THROW(flat.Check());
  EXPECT_THROW(Iso8608Gd0('I'), InputError);
}

}  // namespace
}  // namespace groundcal
