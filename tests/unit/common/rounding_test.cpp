// The real-time floor and round against the standard library, value by value, including the
// cases where an inline version typically goes wrong: halves, negative halves, the signed zero,
// values next to integers, beyond 2^52, infinities and NaN.
#include "common/rounding.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace crest {
namespace {

std::vector<double> Values() {
  std::vector<double> v{0.0,
                        -0.0,
                        0.5,
                        -0.5,
                        1.5,
                        -1.5,
                        2.5,
                        -2.5,
                        0.49999999999999994,
                        -0.49999999999999994,
                        1.0,
                        -1.0,
                        1e-300,
                        -1e-300,
                        4503599627370495.5,
                        -4503599627370495.5,
                        4503599627370496.0,
                        9007199254740993.0,
                        1e18,
                        -1e18,
                        4.6e18,
                        -4.6e18};
  for (double x = -20.0; x <= 20.0; x += 0.25) {
    v.push_back(x);
    v.push_back(std::nextafter(x, 1e9));
    v.push_back(std::nextafter(x, -1e9));
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> wide(-1e6, 1e6);
  for (int i = 0; i < 100000; ++i) v.push_back(wide(rng));
  return v;
}

TEST(Rounding, RoundHalfAwayIsStdRoundToTheBit) {
  for (double x : Values()) {
    const double got = RoundHalfAway(x), want = std::round(x);
    ASSERT_EQ(got, want) << "x = " << x;
    ASSERT_EQ(std::signbit(got), std::signbit(want)) << "x = " << x;
  }
  EXPECT_TRUE(std::isnan(RoundHalfAway(std::nan(""))));
  EXPECT_EQ(RoundHalfAway(std::numeric_limits<double>::infinity()),
            std::numeric_limits<double>::infinity());
}

TEST(Rounding, FloorToInt64IsStdFloorWhereItFitsAndSaturatesElsewhere) {
  for (double x : Values()) {
    if (std::abs(x) >= 4.6e18) continue;
    ASSERT_EQ(FloorToInt64(x), static_cast<int64_t>(std::floor(x))) << "x = " << x;
  }
  constexpr int64_t kLimit = int64_t{1} << 62;
  EXPECT_EQ(FloorToInt64(1e300), kLimit);
  EXPECT_EQ(FloorToInt64(-1e300), -kLimit);
  EXPECT_EQ(FloorToInt64(std::numeric_limits<double>::infinity()), kLimit);
  EXPECT_EQ(FloorToInt64(-std::numeric_limits<double>::infinity()), -kLimit);
  EXPECT_EQ(FloorToInt64(std::nan("")), 0);
}

}  // namespace
}  // namespace crest
