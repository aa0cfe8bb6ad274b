// Road profiles for the simulator: the elevation of the ground under the left and right wheel
// tracks as a function of the distance X along the road.
//
// Three kinds:
//  - flat: z = 0 everywhere;
//  - a sum of sinusoids z(x) = sum A sin(2 pi x / lambda + phase), each under the left track,
//    the right track or both;
//  - ISO 8608 random roughness of class A..H: the displacement PSD is
//      Gd(n) = Gd(n0) (n / n0)^-2,   n0 = 0.1 cycles/m,
//    with Gd(n0) = 16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6 m^3 for classes A..E (x4 per class:
//    F, G, H continue the series). The profile of each track is the harmonic sum
//      z(x) = sum_k A_k sin(2 pi k x / L + phi_k),   n_k = k / L in [n_min, n_max],
//    over the frequency grid of spacing dn = 1/L (L the profile's `length`, after which it
//    repeats), with A_k^2 / 2 = the integral of Gd over the bin [n_k - dn/2, n_k + dn/2] clipped
//    to the band, and phases phi_k drawn uniformly from the seed, independently for the two
//    tracks. So the variance of each track is exactly the integral of the PSD over the band,
//    sigma^2 = Gd(n0) n0^2 (1/n_min - 1/n_max), and the spatial mean of z^2 over one period is
//    exactly that too. The default band is ISO 8608's 0.011 .. 2.83 cycles/m (wavelengths of
//    91 m down to 0.35 m).
//    Evaluated in constant time, whatever the profile's length: the harmonic sum is sampled
//    once, with its slope, on a grid of M equidistant points over the period (M a power of two,
//    at least 8 (k_max + 1), so that the grid is at least 4 times finer than the shortest
//    wavelength's Nyquist spacing: 3 cm at the default band) by two inverse FFTs (cv::dft;
//    exact at the grid points to rounding), and interpolated between them by cubic Hermite
//    interpolation (value and slope at both ends), whose error is below dx^4 / 384 times the
//    largest fourth derivative (road_test measures it). A drive's frames then cost the same at
//    any length (simulate is linear in the frames); ExactElevation sums the harmonics
//    themselves, in time linear in their number.
#pragma once

#include <array>
#include <complex>
#include <cstdint>
#include <vector>

namespace groundcal {

enum class Track { kLeft, kRight };

// Which wheel track a sinusoid lies under.
enum class TrackSelection { kBoth, kLeft, kRight };

struct Sinusoid {
  double amplitude = 0.0;   // m (>= 0)
  double wavelength = 1.0;  // m (> 0)
  double phase_deg = 0.0;   // deg, z = amplitude * sin(2 pi x / wavelength + phase)
  TrackSelection track = TrackSelection::kBoth;
};

enum class RoadType { kFlat, kSinusoids, kIso8608 };

struct RoadOptions {
  RoadType type = RoadType::kFlat;
  // kSinusoids: the terms (at least one).
  std::vector<Sinusoid> sinusoids;
  // kIso8608: the roughness class, 'A' .. 'H'.
  char iso_class = 'C';
  // kIso8608: the band of spatial frequencies, cycles/m (0 < min < max).
  double band_min = 0.011;
  double band_max = 2.83;
  // kIso8608: the period L of the generated profile, m (>= 1 / band_min); the frequency grid
  // has the spacing 1 / L.
  double length = 1000.0;

  // Throws InputError naming the scenario key (`road.band`, `road.sinusoids[1].wavelength`).
  void Check() const;
};

// Gd(n0) of an ISO 8608 class 'A' .. 'H', m^3 (InputError otherwise).
double Iso8608Gd0(char iso_class);
// The PSD Gd(n) of a class at the spatial frequency n (cycles/m), m^3.
double Iso8608Psd(char iso_class, double n);
// The theoretical RMS elevation of a class over a band: sqrt(integral of Gd from n_min to
// n_max) = sqrt(Gd(n0) n0^2 (1/n_min - 1/n_max)), m.
double Iso8608Rms(char iso_class, double n_min, double n_max);

// The elevation of the two wheel tracks along the road.
class RoadProfile {
 public:
  // Flat.
  RoadProfile() = default;
  // The profile of `options`; `seed` draws the phases of an ISO 8608 profile.
  static RoadProfile Make(const RoadOptions& options, std::uint64_t seed);

  // Elevation z (m) of a track at the distance x (m) along the road (ISO 8608: interpolated on
  // the profile's grid, above).
  double Elevation(Track track, double x) const;
  // The same from the harmonic sum itself (no grid), in time linear in the number of terms: the
  // reference that the grid is checked against.
  double ExactElevation(Track track, double x) const;
  // The number of points of an ISO 8608 profile's grid per period (0 for other profiles).
  int GridPoints() const { return static_cast<int>(left_.grid.size()); }
  // The theoretical covariance of a track's elevation at the lag `lag` (m): the mean of
  // z(x) z(x + lag) over x, or over random phases, sum A^2/2 cos(2 pi lag / lambda), m^2.
  double Covariance(Track track, double lag) const;
  // The theoretical RMS elevation of a track, sqrt(Covariance(track, 0)), m. For an ISO 8608
  // profile it is Iso8608Rms of its class and band.
  double TheoreticalRms(Track track) const;
  // The period of an ISO 8608 profile (its `length`); 0 for other profiles.
  double Period() const { return period_; }
  // The number of sinusoidal terms under a track.
  int Terms(Track track) const;

 private:
  struct TrackTerms {
    std::vector<Sinusoid> sinusoids;  // free terms (track selection ignored here)
    // Harmonic terms c_k = A_k e^{i phi_k} for k = first_harmonic, first_harmonic + 1, ...:
    // z = Im(sum c_k e^{i 2 pi k x / period}).
    int first_harmonic = 0;
    std::vector<std::complex<double>> harmonics;
    // The harmonic sum and its slope dz/dx at x_j = j period / M, j = 0 .. M - 1.
    std::vector<std::array<double, 2>> grid;
  };
  // The grid of `terms` (harmonics set), by two inverse FFTs.
  void Sample(TrackTerms* terms) const;
  double HarmonicSum(const TrackTerms& terms, double x) const;
  const TrackTerms& TermsOf(Track track) const { return track == Track::kLeft ? left_ : right_; }

  TrackTerms left_;
  TrackTerms right_;
  double period_ = 0.0;
};

// The road surface between and beyond the wheel tracks: the left track lies at Y = +track/2
// and the right one at Y = -track/2 (G's Y, the vehicle's nominal centre line at Y = 0); the
// elevation is interpolated linearly in Y between them and held constant outside them.
double SurfaceElevation(const RoadProfile& road, double track, double x, double y);

}  // namespace groundcal
