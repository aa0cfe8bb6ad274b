#include "groundcal/road.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <random>
#include <string>

#include "checks.h"
#include "groundcal/error.h"
#include "groundcal/pose.h"
#include "groundcal/random.h"
#include "json_reader.h"

namespace groundcal {
namespace {

using internal::FormatNumber;
using internal::JsonPathIndex;
using sim::CheckFinite;
using sim::CheckNonNegative;
using sim::CheckPositive;
using sim::Fail;

constexpr double kIsoN0 = 0.1;  // cycles/m, ISO 8608's reference spatial frequency
// A profile with more terms than this is surely a typo (and would be slow to evaluate).
constexpr double kMaxHarmonics = 1e6;
// The profile's grid (road.h) has a power of two of at least 8 (k_max + 1) points, k_max =
// band max x length; at most this many (2 x 256 MiB of values and slopes, and the FFT's buffers:
// a 740 km road at the default band).
constexpr std::int64_t kMaxGridPoints = std::int64_t{1} << 24;

// The grid's points for the highest harmonic `last` (RoadProfile::Sample).
std::int64_t GridPointsFor(std::int64_t last) {
  std::int64_t points = 1;
  while (points < 8 * (last + 1)) points *= 2;
  return points;
}

// The integral of Gd(n) = Gd0 n0^2 n^-2 from lo to hi.
double IsoIntegral(char iso_class, double lo, double hi) {
  return Iso8608Gd0(iso_class) * kIsoN0 * kIsoN0 * (1.0 / lo - 1.0 / hi);
}

double SinusoidValue(const Sinusoid& s, double x) {
  return s.amplitude * std::sin(2.0 * kPi * x / s.wavelength + s.phase_deg * kDegToRad);
}

}  // namespace

void RoadOptions::Check() const {
  switch (type) {
    case RoadType::kFlat:
      return;
    case RoadType::kSinusoids:
      if (sinusoids.empty()) Fail("road.sinusoids", "needs at least one sinusoid");
      for (size_t i = 0; i < sinusoids.size(); ++i) {
        const Sinusoid& s = sinusoids[i];
        const std::string path = JsonPathIndex("road.sinusoids", i);
        CheckNonNegative(path + ".amplitude", s.amplitude);
        CheckPositive(path + ".wavelength", s.wavelength);
        CheckFinite(path + ".phase_deg", s.phase_deg);
      }
      return;
    case RoadType::kIso8608: {
      if (iso_class < 'A' || iso_class > 'H') {
        Fail("road.class",
             std::string("must be one of A, B, C, D, E, F, G, H, got \"") + iso_class + "\"");
      }
      if (!(std::isfinite(band_min) && std::isfinite(band_max) && band_min > 0.0 &&
            band_max > band_min)) {
        Fail("road.band", "must be [min, max] cycles/m with 0 < min < max, got [" +
                              FormatNumber(band_min) + ", " + FormatNumber(band_max) + "]");
      }
      if (!(std::isfinite(length) && length * band_min >= 1.0)) {
        Fail("road.length", "must be at least 1 / band min = " + FormatNumber(1.0 / band_min) +
                                " m (the frequency grid has the spacing 1 / length), got " +
                                FormatNumber(length));
      }
      if ((band_max - band_min) * length > kMaxHarmonics) {
        Fail("road.length", "gives " + FormatNumber((band_max - band_min) * length) +
                                " harmonics in the band; at most 1e6 are allowed");
      }
      // Within 1e6 harmonics, a narrow band at high frequencies still needs a fine grid.
      if (band_max * length > static_cast<double>(kMaxGridPoints) ||
          GridPointsFor(std::llround(band_max * length)) > kMaxGridPoints) {
        Fail("road.length",
             "with band max " + FormatNumber(band_max) + " cycles/m needs a profile grid of " +
                 "more than 2^24 points (8 per cycle of the highest harmonic over the length); " +
                 "band max x length must be below " + std::to_string(kMaxGridPoints / 8));
      }
      return;
    }
  }
}

double Iso8608Gd0(char iso_class) {
  if (iso_class < 'A' || iso_class > 'H') {
    throw InputError(std::string("ISO 8608 class must be A..H, got '") + iso_class + "'");
  }
  return 16e-6 * std::pow(4.0, iso_class - 'A');
}

double Iso8608Psd(char iso_class, double n) {
  const double ratio = n / kIsoN0;
  return Iso8608Gd0(iso_class) / (ratio * ratio);
}

double Iso8608Rms(char iso_class, double n_min, double n_max) {
  return std::sqrt(IsoIntegral(iso_class, n_min, n_max));
}

RoadProfile RoadProfile::Make(const RoadOptions& options, std::uint64_t seed) {
  options.Check();
  RoadProfile road;
  switch (options.type) {
    case RoadType::kFlat:
      break;
    case RoadType::kSinusoids:
      for (const Sinusoid& s : options.sinusoids) {
        if (s.track != TrackSelection::kRight) road.left_.sinusoids.push_back(s);
        if (s.track != TrackSelection::kLeft) road.right_.sinusoids.push_back(s);
      }
      break;
    case RoadType::kIso8608: {
      road.period_ = options.length;
      const double dn = 1.0 / options.length;
      const long long first = std::max(1LL, std::llround(options.band_min / dn));
      const long long last = std::llround(options.band_max / dn);
      // Independent phases under the two tracks: one stream each.
      std::mt19937_64 left_rng(SplitMix64(seed ^ 0x6C656674ull));     // "left"
      std::mt19937_64 right_rng(SplitMix64(seed ^ 0x7269676874ull));  // "right"
      for (TrackTerms* terms : {&road.left_, &road.right_}) {
        terms->first_harmonic = static_cast<int>(first);
        terms->harmonics.reserve(static_cast<size_t>(last - first + 1));
      }
      for (long long k = first; k <= last; ++k) {
        const double lo = std::max(options.band_min, (static_cast<double>(k) - 0.5) * dn);
        const double hi = std::min(options.band_max, (static_cast<double>(k) + 0.5) * dn);
        const double amplitude =
            hi > lo ? std::sqrt(2.0 * IsoIntegral(options.iso_class, lo, hi)) : 0.0;
        road.left_.harmonics.push_back(std::polar(amplitude, 2.0 * kPi * Uniform(left_rng)));
        road.right_.harmonics.push_back(std::polar(amplitude, 2.0 * kPi * Uniform(right_rng)));
      }
      road.Sample(&road.left_);
      road.Sample(&road.right_);
      break;
    }
  }
  return road;
}

void RoadProfile::Sample(TrackTerms* terms) const {
  const int last = terms->first_harmonic + static_cast<int>(terms->harmonics.size()) - 1;
  const int points = static_cast<int>(GridPointsFor(last));  // <= kMaxGridPoints (Check)
  // sum_k c_k e^{i 2 pi k j / M}: OpenCV's inverse DFT without scaling; the slope's terms are
  // c_k i 2 pi k / L.
  cv::Mat value(1, points, CV_64FC2, cv::Scalar::all(0.0));
  cv::Mat slope(1, points, CV_64FC2, cv::Scalar::all(0.0));
  for (std::size_t j = 0; j < terms->harmonics.size(); ++j) {
    const int k = terms->first_harmonic + static_cast<int>(j);
    const std::complex<double> c = terms->harmonics[j];
    const std::complex<double> d = c * std::complex<double>(0.0, 2.0 * kPi * k / period_);
    value.at<cv::Vec2d>(0, k) = cv::Vec2d(c.real(), c.imag());
    slope.at<cv::Vec2d>(0, k) = cv::Vec2d(d.real(), d.imag());
  }
  cv::dft(value, value, cv::DFT_INVERSE | cv::DFT_COMPLEX_OUTPUT);
  cv::dft(slope, slope, cv::DFT_INVERSE | cv::DFT_COMPLEX_OUTPUT);
  terms->grid.resize(static_cast<std::size_t>(points));
  for (int j = 0; j < points; ++j) {
    terms->grid[static_cast<std::size_t>(j)] = {value.at<cv::Vec2d>(0, j)[1],
                                                slope.at<cv::Vec2d>(0, j)[1]};
  }
}

double RoadProfile::HarmonicSum(const TrackTerms& terms, double x) const {
  // Im(sum_j c_j w^(first + j)) with w = e^{i 2 pi x / L}, by Horner's rule (|w| = 1, so the
  // rounding errors stay at the level of the sum's own).
  const double cycles = x / period_;
  const double turn = 2.0 * kPi * (cycles - std::floor(cycles));
  const std::complex<double> w = std::polar(1.0, turn);
  std::complex<double> sum = terms.harmonics.back();
  for (size_t j = terms.harmonics.size() - 1; j-- > 0;) sum = sum * w + terms.harmonics[j];
  const double first_cycles = static_cast<double>(terms.first_harmonic) * cycles;
  sum *= std::polar(1.0, 2.0 * kPi * (first_cycles - std::floor(first_cycles)));
  return sum.imag();
}

double RoadProfile::Elevation(Track track, double x) const {
  const TrackTerms& terms = TermsOf(track);
  double z = 0.0;
  for (const Sinusoid& s : terms.sinusoids) z += SinusoidValue(s, x);
  if (!terms.grid.empty()) {
    // Cubic Hermite between the grid points around x (within the period).
    const std::size_t points = terms.grid.size();
    const double cycles = x / period_;
    const double u = (cycles - std::floor(cycles)) * static_cast<double>(points);
    const double floor_u = std::floor(u);
    const double t = u - floor_u;
    const std::size_t j = static_cast<std::size_t>(floor_u) % points;
    const std::array<double, 2>& a = terms.grid[j];
    const std::array<double, 2>& b = terms.grid[(j + 1) % points];
    const double h = period_ / static_cast<double>(points);
    const double t2 = t * t, t3 = t2 * t;
    z += (2.0 * t3 - 3.0 * t2 + 1.0) * a[0] + (t3 - 2.0 * t2 + t) * h * a[1] +
         (3.0 * t2 - 2.0 * t3) * b[0] + (t3 - t2) * h * b[1];
  }
  return z;
}

double RoadProfile::ExactElevation(Track track, double x) const {
  const TrackTerms& terms = TermsOf(track);
  double z = 0.0;
  for (const Sinusoid& s : terms.sinusoids) z += SinusoidValue(s, x);
  if (!terms.harmonics.empty()) z += HarmonicSum(terms, x);
  return z;
}

double RoadProfile::Covariance(Track track, double lag) const {
  const TrackTerms& terms = TermsOf(track);
  double c = 0.0;
  for (const Sinusoid& s : terms.sinusoids) {
    c += 0.5 * s.amplitude * s.amplitude * std::cos(2.0 * kPi * lag / s.wavelength);
  }
  for (size_t j = 0; j < terms.harmonics.size(); ++j) {
    const double n = static_cast<double>(terms.first_harmonic + static_cast<int>(j)) / period_;
    c += 0.5 * std::norm(terms.harmonics[j]) * std::cos(2.0 * kPi * n * lag);
  }
  return c;
}

double RoadProfile::TheoreticalRms(Track track) const { return std::sqrt(Covariance(track, 0.0)); }

int RoadProfile::Terms(Track track) const {
  const TrackTerms& terms = TermsOf(track);
  return static_cast<int>(terms.sinusoids.size() + terms.harmonics.size());
}

double SurfaceElevation(const RoadProfile& road, double track, double x, double y) {
  const double t = std::clamp((y + 0.5 * track) / track, 0.0, 1.0);
  const double right = road.Elevation(Track::kRight, x);
  if (t == 0.0) return right;
  const double left = road.Elevation(Track::kLeft, x);
  return right + t * (left - right);
}

}  // namespace groundcal
