#pragma once
// Scalar types and unit conversions used throughout the crone library.

#include <cmath>
#include <complex>
#include <numbers>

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

}  // namespace crest::crone
