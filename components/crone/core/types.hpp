#pragma once
// Scalar types and unit conversions used throughout the crone library.

#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <vector>

namespace crest::crone {

using Complex = std::complex<double>;

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

inline constexpr double HzToRadS(double hz) { return kTwoPi * hz; }
inline constexpr double RadSToHz(double omega_rad_s) { return omega_rad_s / kTwoPi; }
inline constexpr double DegToRad(double deg) { return deg * kPi / 180.0; }
inline constexpr double RadToDeg(double rad) { return rad * 180.0 / kPi; }
inline double MagnitudeToDb(double magnitude) { return 20.0 * std::log10(magnitude); }

// Wraps an angle into (-pi, pi].
inline double WrapPi(double angle_rad) {
  double wrapped = std::remainder(angle_rad, kTwoPi);
  return wrapped <= -kPi ? wrapped + kTwoPi : wrapped;
}

// The phases of values in order (along a frequency grid), unwrapped: each within pi of the one
// before. The first finite one is its arg, or with start_rad its branch nearest start_rad (to lay
// measured points on a prediction's branch). A non-finite value gives NaN and is passed over.
inline std::vector<double> UnwrappedPhase(
    const std::vector<Complex>& values,
    double start_rad = std::numeric_limits<double>::quiet_NaN()) {
  std::vector<double> out;
  out.reserve(values.size());
  double last = start_rad;
  for (const Complex& v : values) {
    if (!std::isfinite(v.real()) || !std::isfinite(v.imag())) {
      out.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    last = std::isnan(last) ? std::arg(v) : last + WrapPi(std::arg(v) - last);
    out.push_back(last);
  }
  return out;
}

}  // namespace crest::crone
