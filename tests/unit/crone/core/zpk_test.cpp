#include "crone/core/zpk.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "support/paper.hpp"

namespace crest::crone {
namespace {

using test::paper::Horner;

TEST(Zpk, FromPolynomialsMatchesThePolynomialItCameFrom) {
  const Zpk plant =
      Zpk::FromPolynomials(test::paper::kPlantNumerator, test::paper::kPlantDenominator);
  ASSERT_EQ(plant.poles().size(), 2u);
  EXPECT_TRUE(plant.zeros().empty());
  for (double w : {0.1, 1.0, 16.0, 100.0, 628.3, 1e4}) {
    const Complex expected =
        Horner(test::paper::kPlantNumerator, w) / Horner(test::paper::kPlantDenominator, w);
    EXPECT_NEAR(std::abs(plant.Evaluate(w) / expected - 1.0), 0.0, 1e-12) << "w = " << w;
  }
}

TEST(Zpk, PhaseIsContinuousThroughResonanceAndDelay) {
  const Zpk plant = Zpk::FromPolynomials(test::paper::kPlantNumerator,
                                         test::paper::kPlantDenominator, test::paper::kPlantDelayS);
  double previous = plant.PhaseRad(0.01);
  EXPECT_NEAR(previous, 0.0, 1e-3);
  for (int i = 1; i <= 4000; ++i) {
    const double w = 0.01 * std::pow(1e7, i / 4000.0);
    const double phase = plant.PhaseRad(w);
    // A branch jump would be 2 pi; the lightly damped resonance turns ~0.1 rad per grid step.
    EXPECT_LT(std::abs(phase - previous), 0.5) << "jump at w = " << w;
    // The continuous phase agrees with the principal argument modulo 2 pi.
    EXPECT_NEAR(WrapPi(phase - std::arg(plant.Evaluate(w))), 0.0, 1e-9);
    previous = phase;
  }
  // Without delay: the plant's own closed form.
  const Zpk no_delay = plant.WithoutDelay();
  for (double w : {1.0, 16.0, 628.3, 5000.0})
    EXPECT_NEAR(no_delay.PhaseRad(w), test::paper::PlantPhaseRad(w), 1e-12);
  EXPECT_NEAR(plant.PhaseRad(1e4) - no_delay.PhaseRad(1e4), -1e4 * 2.5e-4, 1e-12);
}

TEST(Zpk, RootsAtTheOriginAndNegativeGain) {
  const Zpk integrator(2.0, {}, {Complex(0.0, 0.0)});
  EXPECT_NEAR(integrator.PhaseRad(3.0), -kPi / 2.0, 1e-15);
  EXPECT_NEAR(integrator.Magnitude(4.0), 0.5, 1e-15);
  const Zpk negative(-1.0, {Complex(-1.0, 0.0)}, {Complex(-10.0, 0.0)});
  EXPECT_NEAR(negative.PhaseRad(1e-6), -kPi, 1e-6);
  EXPECT_DOUBLE_EQ(negative.NormalizedGain(), -0.1);
}

TEST(Zpk, RightHalfPlaneZeroHasContinuousNonMinimumPhase) {
  // (1 - s) / (1 + s): an all-pass whose phase goes from 0 to -180 deg.
  const Zpk allpass(-1.0, {Complex(1.0, 0.0)}, {Complex(-1.0, 0.0)});
  EXPECT_NEAR(allpass.PhaseRad(1.0), -kPi / 2.0, 1e-12);
  EXPECT_NEAR(allpass.PhaseRad(1e6), -kPi, 1e-5);
  EXPECT_NEAR(allpass.Magnitude(7.0), 1.0, 1e-14);
}

TEST(Zpk, SeriesAddsRootsAndDelays) {
  const Zpk a(2.0, {Complex(-1.0, 0.0)}, {Complex(-3.0, 0.0)}, 1e-3);
  const Zpk b(5.0, {}, {Complex(-2.0, 4.0), Complex(-2.0, -4.0)}, 2e-3);
  const Zpk ab = a * b;
  EXPECT_DOUBLE_EQ(ab.delay_s(), 3e-3);
  for (double w : {0.3, 3.0, 30.0}) {
    EXPECT_NEAR(std::abs(ab.Evaluate(w) - a.Evaluate(w) * b.Evaluate(w)), 0.0,
                1e-13 * std::abs(ab.Evaluate(w)));
  }
}

TEST(Zpk, RejectsUnpairedComplexRootsAndNonFiniteValues) {
  EXPECT_THROW(Zpk(1.0, {Complex(-1.0, 2.0)}, {Complex(-3.0, 0.0)}), InvalidSpec);
  EXPECT_THROW(Zpk(NAN, {}, {Complex(-3.0, 0.0)}), InvalidSpec);
  EXPECT_THROW(Zpk(1.0, {}, {Complex(INFINITY, 0.0)}), InvalidSpec);
  EXPECT_THROW(Zpk(1.0, {}, {}, -1.0), InvalidSpec);
  EXPECT_THROW(Zpk::FromPolynomials({1.0}, {0.0, 0.0}), InvalidSpec);
  EXPECT_THROW(Zpk::FromPolynomials({NAN}, {1.0, 1.0}), InvalidSpec);
}

}  // namespace
}  // namespace crest::crone
