#include "crone/design/oustaloup.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

TEST(Oustaloup, HalfOrderOnOneToHundred) {
  // a = 0.5 on [1, 100] rad/s at 10 rad/s: 38.535 deg (N = 2), 39.492 deg (N = 4); exact 39.289.
  EXPECT_NEAR(RadToDeg(Oustaloup(0.5, 1.0, 100.0, 2).PhaseRad(10.0)), 38.535, 5e-4);
  EXPECT_NEAR(RadToDeg(Oustaloup(0.5, 1.0, 100.0, 4).PhaseRad(10.0)), 39.492, 5e-4);
  EXPECT_NEAR(RadToDeg(0.5 * (std::atan(10.0) - std::atan(0.1))), 39.289, 5e-4);
  for (int n = 1; n <= 10; ++n) {
    EXPECT_NEAR(Oustaloup(0.5, 1.0, 100.0, n).Magnitude(10.0), std::sqrt(10.0), 1e-12) << n;
  }
}

TEST(Oustaloup, UnitDcGainAndHighFrequencyGainRToTheA) {
  for (double a : {-0.7, 0.3, 1.0, 1.71, 2.5}) {
    const Zpk h = Oustaloup(a, 78.54, 5026.5, 4);
    EXPECT_NEAR(h.NormalizedGain(), 1.0, 1e-12) << a;
    EXPECT_NEAR(h.Magnitude(1e-3), 1.0, 1e-6) << a;
    EXPECT_NEAR(h.Magnitude(1e9) / std::pow(5026.5 / 78.54, a), 1.0, 1e-5) << a;
    // Symmetric about the geometric centre: |H(j sqrt(wb wh))| = r^(a/2).
    EXPECT_NEAR(h.Magnitude(std::sqrt(78.54 * 5026.5)), std::pow(5026.5 / 78.54, a / 2.0), 1e-10);
  }
}

TEST(Oustaloup, RippleShrinksWithMoreCells) {
  double previous = 1e9;
  for (int n : {2, 4, 8, 16}) {
    const double ripple = OustaloupPhaseRipple(0.5, 1.0, 100.0, n);
    EXPECT_LT(ripple, previous);
    previous = ripple;
  }
  EXPECT_LT(previous, DegToRad(0.05));
}

TEST(Oustaloup, OrderBeyondTheCellsIsRejected) {
  EXPECT_THROW(Oustaloup(1.71, 1.0, 100.0, 1), InvalidSpec);
  EXPECT_THROW(Oustaloup(4.0, 1.0, 100.0, 4), InvalidSpec);
  EXPECT_THROW(Oustaloup(0.5, 100.0, 1.0, 4), InvalidSpec);
  EXPECT_THROW(Oustaloup(0.5, 1.0, 100.0, 0), InvalidSpec);
  EXPECT_NO_THROW(Oustaloup(3.9, 1.0, 100.0, 4));
}

}  // namespace
}  // namespace crest::crone
