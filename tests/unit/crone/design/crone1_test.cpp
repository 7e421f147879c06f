#include "crone/design/crone1.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "crone/df/describing_function.hpp"
#include "support/paper.hpp"

namespace crest::crone {
namespace {

Plant PaperPlant() {
  return Plant::FromModel(Zpk::FromPolynomials(
      test::paper::kPlantNumerator, test::paper::kPlantDenominator, test::paper::kPlantDelayS));
}

ResetSpec TableIReset() { return {ResetStrategy::kLag, 0.5, 0.5}; }

// eq. (alpha) written out here from the plant's own phase formula.
double IndependentNu(const Crone1Spec& s, double phase_lead_rad) {
  const double wcg = HzToRadS(s.crossover_hz);
  const double num = -kPi + DegToRad(s.phase_margin_deg) - test::paper::PlantPhaseRad(wcg) +
                     std::atan(wcg / HzToRadS(s.lowpass_corner_hz)) +
                     (kPi / 2 - std::atan(wcg / HzToRadS(s.integrator_corner_hz))) - phase_lead_rad;
  return num /
         (std::atan(wcg / HzToRadS(s.lead_corner_hz)) - std::atan(wcg / HzToRadS(s.lag_corner_hz)));
}

TEST(Crone1, TableIOrdersAndPhaseLead) {
  const CroneResetDesign d = DesignCroneReset(PaperPlant(), Crone1Spec{}, TableIReset());
  EXPECT_NEAR(d.nu_linear, IndependentNu(Crone1Spec{}, 0.0), 1e-12);
  EXPECT_NEAR(d.nu, IndependentNu(Crone1Spec{}, d.phase_lead_rad), 1e-12);
  EXPECT_NEAR(d.nu_linear, 0.84982, 1e-5);
  EXPECT_NEAR(RadToDeg(d.phase_lead_rad), 10.5257, 1e-4);
  EXPECT_NEAR(d.nu, 0.71087, 1e-5);
  EXPECT_NEAR(d.oustaloup_exponent, d.nu + 1.0, 0.0);
}

TEST(Crone1, TableIReproducesEqCronereset1) {
  const CroneResetDesign d = DesignCroneReset(PaperPlant(), Crone1Spec{}, TableIReset());
  for (int i = 0; i <= 200; ++i) {
    const double w = HzToRadS(std::pow(5000.0, i / 200.0));  // 1 Hz to 5 kHz
    const Complex paper = test::paper::Horner(test::paper::kCrNumerator, w) /
                          test::paper::Horner(test::paper::kCrDenominator, w);
    const Complex ours = d.reset_base_tf.Evaluate(w);
    EXPECT_NEAR(std::abs(ours) / std::abs(paper), 1.0, 0.005) << RadSToHz(w) << " Hz";
    EXPECT_NEAR(RadToDeg(std::arg(ours / paper)), 0.0, 0.1) << RadSToHz(w) << " Hz";
  }
}

TEST(Crone1, TableIReproducesEqCronereset2) {
  const CroneResetDesign d = DesignCroneReset(PaperPlant(), Crone1Spec{}, TableIReset());
  double worst_magnitude = 0.0, worst_phase = 0.0;
  for (int i = 0; i <= 400; ++i) {
    const double w = HzToRadS(std::pow(5000.0, i / 400.0));
    const Complex paper = test::paper::Horner(test::paper::kCnrNumerator, w) /
                          test::paper::Horner(test::paper::kCnrDenominator, w);
    const Complex ours = d.nonreset.Evaluate(w);
    worst_magnitude = std::max(worst_magnitude, std::abs(std::abs(ours) / std::abs(paper) - 1.0));
    worst_phase = std::max(worst_phase, std::abs(RadToDeg(std::arg(ours / paper))));
  }
  // Issue tolerance 0.5 % and 0.1 deg; measured 0.043 % and 0.0145 deg (the paper prints four
  // significant digits).
  EXPECT_LT(worst_magnitude, 0.005);
  EXPECT_LT(worst_phase, 0.1);
  EXPECT_LT(worst_magnitude, 0.0006);
  EXPECT_LT(worst_phase, 0.02);
}

TEST(Crone1, C0GivesUnitLoopGainAtCrossover) {
  const Plant plant = PaperPlant();
  const double wcg = HzToRadS(100.0);
  Crone1Spec spec;
  const CroneResetDesign df = DesignCroneReset(plant, spec, TableIReset());
  EXPECT_NEAR(std::abs(df.ControllerResponse(wcg) * plant.Evaluate(wcg, true)), 1.0, 1e-12);
  spec.c0_gain = C0Gain::kLinear;
  const CroneResetDesign lin = DesignCroneReset(plant, spec, TableIReset());
  EXPECT_NEAR(std::abs(lin.nonreset.Evaluate(wcg) * lin.reset_base_tf.Evaluate(wcg) *
                       plant.Evaluate(wcg, true)),
              1.0, 1e-12);
  // The DF gain of the reset part exceeds its linear gain at w_cg, so C0 is smaller with it.
  EXPECT_LT(df.c0, lin.c0);
  EXPECT_NEAR(df.c0, 90254.38, 0.05);
}

TEST(Crone1, IncludingTheDelayAddsItsPhaseToTheSpec) {
  Crone1Spec spec;
  spec.include_delay_in_design = true;
  const CroneResetDesign d = DesignCroneReset(PaperPlant(), spec, TableIReset());
  const double wcg = HzToRadS(100.0);
  const double extra = wcg * test::paper::kPlantDelayS /
                       (std::atan(wcg / HzToRadS(12.5)) - std::atan(wcg / HzToRadS(800.0)));
  EXPECT_NEAR(d.nu - IndependentNu(Crone1Spec{}, d.phase_lead_rad), extra, 1e-12);
}

TEST(Crone1, MeasuredFrequencyDataGivesTheModelDesign) {
  const Zpk model = Zpk::FromPolynomials(test::paper::kPlantNumerator,
                                         test::paper::kPlantDenominator, test::paper::kPlantDelayS);
  std::vector<double> w;
  std::vector<Complex> v;
  for (int i = 0; i <= 3000; ++i) {
    w.push_back(HzToRadS(0.1 * std::pow(1e5, i / 3000.0)));
    v.push_back(model.Evaluate(w.back()));
  }
  const Plant data = Plant::FromData(FrequencyData(w, v), test::paper::kPlantDelayS);
  const CroneResetDesign a = DesignCroneReset(PaperPlant(), Crone1Spec{}, TableIReset());
  const CroneResetDesign b = DesignCroneReset(data, Crone1Spec{}, TableIReset());
  EXPECT_NEAR(a.nu, b.nu, 1e-5);
  EXPECT_NEAR(a.c0 / b.c0, 1.0, 1e-5);
}

TEST(Crone1, StrategiesMultiplyToTheSameLinearController) {
  // With p = 1 every strategy's Sigma_nr Sigma_r is C_F (exact fractional factor aside, the
  // Oustaloup factors differ in exponent, so compare the order and the exact-form identity).
  const Plant plant = PaperPlant();
  for (ResetStrategy s : {ResetStrategy::kIntegrator, ResetStrategy::kFirstOrderFilter,
                          ResetStrategy::kLag, ResetStrategy::kNone}) {
    const CroneResetDesign d = DesignCroneReset(plant, Crone1Spec{}, {s, 0.0, 1.0});
    EXPECT_NEAR(d.nu, d.nu_linear, 1e-12) << ToString(s);
    EXPECT_NEAR(d.phase_lead_rad, 0.0, 1e-12) << ToString(s);
    EXPECT_NEAR(
        std::abs(d.ControllerResponse(HzToRadS(100.0)) * plant.Evaluate(HzToRadS(100.0), true)),
        1.0, 1e-12);
  }
}

// The bad spec cases of the issue, each naming its key.
std::string KeyOf(const Crone1Spec& spec, const ResetSpec& reset) {
  try {
    DesignCroneReset(PaperPlant(), spec, reset);
  } catch (const InvalidSpec& e) {
    return e.key();
  }
  return "no error";
}

TEST(Crone1, BadSpecsNameTheirKey) {
  Crone1Spec s;
  s.lead_corner_hz = 900.0;
  EXPECT_EQ(KeyOf(s, TableIReset()), "design.lead_corner_hz");
  s = {};
  s.crossover_hz = NAN;
  EXPECT_EQ(KeyOf(s, TableIReset()), "design.crossover_hz");
  s = {};
  s.crossover_hz = 2000.0;  // nu = 1.9 needed: out of reach
  EXPECT_EQ(KeyOf(s, TableIReset()), "design.crossover_hz");
  s = {};
  s.oustaloup_cells = 1;  // nu* + 1 = 1.71 needs at least two cells
  EXPECT_EQ(KeyOf(s, TableIReset()), "design.oustaloup_cells");
  EXPECT_EQ(KeyOf(Crone1Spec{}, {ResetStrategy::kLag, -0.1, 0.5}), "reset.gamma");
  EXPECT_EQ(KeyOf(Crone1Spec{}, {ResetStrategy::kLag, 0.5, 1.01}), "reset.p");
  s = {};
  s.integrator_order = 0;
  EXPECT_EQ(KeyOf(s, {ResetStrategy::kIntegrator, 0.0, 0.0}), "design.integrator_order");
  s = {};
  s.phase_margin_deg = 190.0;
  EXPECT_EQ(KeyOf(s, TableIReset()), "design.phase_margin_deg");
}

TEST(Crone1, UnreachableCrossoverMessageExplains) {
  Crone1Spec s;
  s.crossover_hz = 2000.0;
  try {
    DesignCroneReset(PaperPlant(), s, TableIReset());
    FAIL();
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("design.crossover_hz = 2000 is out of reach"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace crest::crone
