#include "crone/core/sections.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

// A transfer function with every kind of root: origin, real, complex pairs, more zeros than one
// section can take near a pole pair.
Zpk Mixed() {
  return Zpk(
      3.7, {Complex(-5.0, 0.0), Complex(-200.0, 300.0), Complex(-200.0, -300.0), Complex(0.0, 0.0)},
      {Complex(0.0, 0.0), Complex(-1.0, 0.0), Complex(-40.0, 0.0), Complex(-50.0, 80.0),
       Complex(-50.0, -80.0), Complex(-7000.0, 0.0)});
}

TEST(Cascade, EvaluatesLikeTheZpkItCameFrom) {
  const Zpk h = Mixed();
  const Cascade c = ToCascade(h);
  EXPECT_EQ(c.order(), 6);
  for (const Section& s : c.sections) {
    // Proper sections only.
    const int num_order = s.num[0] != 0.0 ? 2 : (s.num[1] != 0.0 ? 1 : 0);
    EXPECT_LE(num_order, s.order());
  }
  for (double w : {0.01, 1.0, 37.0, 400.0, 1e4, 1e6}) {
    EXPECT_NEAR(std::abs(c.Evaluate(w) / h.Evaluate(w) - 1.0), 0.0, 1e-12) << "w = " << w;
  }
}

TEST(Cascade, ComplexZerosWithOnlyRealPolesMergeTwoPoleSlots) {
  const Zpk h(1.0, {Complex(-10.0, 10.0), Complex(-10.0, -10.0)},
              {Complex(-1.0, 0.0), Complex(-100.0, 0.0)});
  const Cascade c = ToCascade(h);
  ASSERT_EQ(c.sections.size(), 1u);
  for (double w : {0.5, 14.0, 300.0})
    EXPECT_NEAR(std::abs(c.Evaluate(w) / h.Evaluate(w) - 1.0), 0.0, 1e-12);
}

TEST(Cascade, ImproperIsRejected) {
  EXPECT_THROW(ToCascade(Zpk(1.0, {Complex(-1.0, 0.0), Complex(-2.0, 0.0)}, {Complex(-3.0, 0.0)})),
               InvalidSpec);
}

TEST(Tustin, EqualsTheContinuousResponseAtTheWarpedFrequency) {
  // Independent statement of the Tustin map: H_d(e^{jwT}) = H(c (z - 1)/(z + 1)), and the
  // continuous frequency that maps to w is (2/T) tan(w T/2) (no prewarp).
  const Cascade c = ToCascade(Mixed());
  const double t = 5e-5;
  const DiscreteCascade d = Tustin(c, t);
  for (double w : {1.0, 100.0, 3000.0, 20000.0}) {
    const double warped = 2.0 / t * std::tan(w * t / 2.0);
    EXPECT_NEAR(std::abs(d.Evaluate(w) / c.Evaluate(warped) - 1.0), 0.0, 1e-9) << "w = " << w;
  }
}

TEST(Tustin, PrewarpMakesThePrewarpFrequencyExact) {
  const Cascade c = ToCascade(Mixed());
  const double t = 5e-5, wp = 2.0 * kPi * 1000.0;
  const DiscreteCascade d = Tustin(c, t, wp);
  EXPECT_NEAR(std::abs(d.Evaluate(wp) / c.Evaluate(wp) - 1.0), 0.0, 1e-10);
  EXPECT_THROW(Tustin(c, t, 2.0 * kPi * 20000.0), InvalidSpec);  // above Nyquist
}

}  // namespace
}  // namespace crest::crone
