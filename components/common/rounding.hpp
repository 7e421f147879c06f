#pragma once
// floor and round for the real-time path. Debian builds for baseline x86-64 (no SSE4.1 roundsd),
// so std::floor and std::round are calls into libm; these are exact inline equivalents, and they
// saturate instead of invoking undefined behaviour when the value does not fit.

#include <cmath>
#include <cstdint>

namespace crest {

// floor(v) as an integer; NaN gives 0, values beyond +-2^62 saturate there.
inline int64_t FloorToInt64(double v) noexcept {
  constexpr double kLimit = 4611686018427387904.0;  // 2^62
  if (!(v > -kLimit)) return v != v ? 0 : -static_cast<int64_t>(kLimit);
  if (!(v < kLimit)) return static_cast<int64_t>(kLimit);
  const int64_t t = static_cast<int64_t>(v);  // truncates towards zero
  return static_cast<double>(t) > v ? t - 1 : t;
}

// std::round(v) (halves away from zero) for finite v; NaN and infinities come back unchanged.
// Branch-free: a DAC's rounding decision is random from sample to sample and would mispredict.
inline double RoundHalfAway(double v) noexcept {
  constexpr double kExact = 4503599627370496.0;  // 2^52: from here on every double is an integer
  if (!(std::abs(v) < kExact)) return v;
  const double t = static_cast<double>(static_cast<int64_t>(v));  // trunc
  const double frac = v - t;                                      // exact
  const double r = t + static_cast<double>(frac >= 0.5) - static_cast<double>(frac <= -0.5);
  return std::copysign(r, v);  // keeps the sign of zero, like std::round
}

}  // namespace crest
