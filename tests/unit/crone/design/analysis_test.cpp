#include "crone/design/analysis.hpp"

#include <gtest/gtest.h>

#include "support/paper.hpp"

namespace crest::crone {
namespace {

Plant PaperPlant(double delay_s = test::paper::kPlantDelayS) {
  return Plant::FromModel(
      Zpk::FromPolynomials(test::paper::kPlantNumerator, test::paper::kPlantDenominator, delay_s));
}

TEST(Margins, IntegratorWithDelayHasClosedFormMargins) {
  // L = exp(-s tau)/s: crossover 1 rad/s, PM = pi/2 - tau, phase crossover pi/(2 tau),
  // GM = -20 log10(2 tau/pi).
  const double tau = 0.3;
  const LoopFunction loop = [tau](double w) {
    return LoopPoint{std::polar(1.0 / w, -kPi / 2 - w * tau), -kPi / 2 - w * tau};
  };
  const Margins m = ComputeMargins(loop, 1e-3, 1e3);
  ASSERT_TRUE(m.crossover_rad_s && m.phase_margin_rad && m.gain_margin_db);
  EXPECT_NEAR(*m.crossover_rad_s, 1.0, 1e-10);
  EXPECT_NEAR(*m.phase_margin_rad, kPi / 2 - tau, 1e-10);
  EXPECT_NEAR(*m.phase_crossover_rad_s, kPi / (2 * tau), 1e-9);
  EXPECT_NEAR(*m.gain_margin_db, -20 * std::log10(2 * tau / kPi), 1e-9);
}

TEST(Margins, TableIDesignOnThePlantWithDelay) {
  const Plant plant = PaperPlant();
  const CroneResetDesign d = DesignCroneReset(plant, Crone1Spec{}, {ResetStrategy::kLag, 0.5, 0.5});
  const DesignAnalysis a = AnalyzeDesign(d, plant);
  ASSERT_TRUE(a.margins.crossover_rad_s && a.margins.phase_margin_rad && a.margins.gain_margin_db);
  const LoopFunction loop = OpenLoop(d, plant, true);
  // At the reported crossover |L| = 1 and the margin is 180 deg + arg L.
  EXPECT_NEAR(std::abs(loop(*a.margins.crossover_rad_s).value), 1.0, 1e-10);
  EXPECT_NEAR(*a.margins.phase_margin_rad, WrapPi(loop(*a.margins.crossover_rad_s).phase_rad + kPi),
              1e-12);
  EXPECT_NEAR(WrapPi(loop(*a.margins.phase_crossover_rad_s).phase_rad + kPi), 0.0, 1e-9);
  // C0 puts the crossover at w_cg exactly; the 250 us delay costs 9 deg there and the Oustaloup
  // ripple about 2 deg of the 55 deg spec.
  EXPECT_NEAR(RadSToHz(*a.margins.crossover_rad_s), 100.0, 1e-6);
  EXPECT_NEAR(RadToDeg(*a.margins.phase_margin_rad), 43.97, 0.01);
  // A brute-force scan finds no crossover with a smaller margin.
  for (int i = 0; i <= 20000; ++i) {
    const double w = 1.0 * std::pow(1e6, i / 20000.0);
    const LoopPoint p = loop(w);
    if (std::abs(std::abs(p.value) - 1.0) < 1e-3) {
      EXPECT_GE(WrapPi(p.phase_rad + kPi), *a.margins.phase_margin_rad - 1e-3);
    }
  }
  // The continuous phase is the principal argument modulo 2 pi.
  for (double hz : {1.0, 100.0, 3000.0}) {
    const LoopPoint p = loop(HzToRadS(hz));
    EXPECT_NEAR(WrapPi(p.phase_rad - std::arg(p.value)), 0.0, 1e-9);
  }
}

// Section III: full reset (gamma = 0, p = 0), delay-free plant, 100 Hz bandwidth, Table I corners;
// gain advantage at 1 kHz over the linear CRONE design (p = 1). The paper prints 10.9, 8.2 and
// 7.4 dB to one decimal, so its values are known to +-0.05 dB; with N = 4 Oustaloup cells for
// every fractional factor (as in the paper's section V) we get 10.91, 8.21 and 7.37 dB. With the
// exact fractional factor instead the first-order-filter and lag figures would be 8.90 and
// 8.02 dB: the paper's figures include the Oustaloup approximation.
TEST(GainAdvantage, SectionIIIFullResetAtOneKilohertz) {
  const Plant plant = PaperPlant(0.0);
  const std::pair<ResetStrategy, double> cases[] = {{ResetStrategy::kIntegrator, 10.9},
                                                    {ResetStrategy::kFirstOrderFilter, 8.2},
                                                    {ResetStrategy::kLag, 7.4}};
  for (auto [strategy, paper_db] : cases) {
    const CroneResetDesign reset = DesignCroneReset(plant, Crone1Spec{}, {strategy, 0.0, 0.0});
    const CroneResetDesign linear = DesignCroneReset(plant, Crone1Spec{}, {strategy, 0.0, 1.0});
    const double db = GainAdvantageDb(OpenLoop(reset, plant, false), OpenLoop(linear, plant, false),
                                      HzToRadS(1000.0), HzToRadS(100.0));
    EXPECT_NEAR(db, paper_db, 0.05) << ToString(strategy);
  }
}

TEST(GainAdvantage, SignConventionFavoursHighGainBelowAndLowGainAbove) {
  const LoopFunction high = [](double w) { return LoopPoint{Complex(2.0 / w, 0), 0}; };
  const LoopFunction low = [](double w) { return LoopPoint{Complex(1.0 / w, 0), 0}; };
  EXPECT_NEAR(GainAdvantageDb(high, low, 1.0, 10.0), 20 * std::log10(2.0), 1e-12);
  EXPECT_NEAR(GainAdvantageDb(high, low, 100.0, 10.0), -20 * std::log10(2.0), 1e-12);
}

}  // namespace
}  // namespace crest::crone
