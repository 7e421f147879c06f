#include "crone/sim/harmonics.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

TEST(SineAmplitude, RecoversEachHarmonicOfAKnownSignal) {
  const int n = 1000, cycles = 7;
  std::vector<double> x(n);
  for (int k = 0; k < n; ++k) {
    const double th = kTwoPi * cycles * k / n;
    x[k] = 0.3 + 2.0 * std::sin(th + 0.4) + 0.5 * std::sin(3 * th - 1.1) + 0.01 * std::sin(5 * th);
  }
  EXPECT_NEAR(std::abs(SineAmplitude(x, cycles, 1) - std::polar(2.0, 0.4)), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(SineAmplitude(x, cycles, 3) - std::polar(0.5, -1.1)), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(SineAmplitude(x, cycles, 5) - 0.01), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(SineAmplitude(x, cycles, 2)), 0.0, 1e-12);
  EXPECT_THROW(SineAmplitude(std::vector<double>{}, 1, 1), InvalidSpec);
}

}  // namespace
}  // namespace crest::crone
