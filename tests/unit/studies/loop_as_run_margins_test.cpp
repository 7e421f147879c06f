// The phase margin a controller file predicts for the loop as it runs
// (studies::PredictedSampledLoop: sections, zero-order hold, latency budget, plant delay) against
// the one identified on the plant emulator's loop (stepped sine at the sensor, in process: crest
// simulate's loop, which a lockstep deployment reproduces to the bit). A stage other than the
// paper's: 2.5 kg on flexures, 8 Hz, damping 0.02, 150 us delay, crossover 150 Hz, at 4 kHz and 10
// kHz, with and without a latency budget, linear (p = 1: the prediction is exact) and resetting (p
// = gamma = 0.5: the describing-function form). Goal of issue 32: within 0.5 deg (measured: within
// 0.01 deg linear, 0.05 deg resetting; full reset, p = 0, is 0.74 deg off and is not claimed); the
// continuous prediction misses by 2.7 to 20 deg.
#include <gtest/gtest.h>

#include <cmath>

#include "crone/identification/estimators.hpp"
#include "design/controller_design.hpp"
#include "io/design_config.hpp"
#include "studies/identification.hpp"

namespace crest::studies {
namespace {

using namespace components;

// The stage as a design config: m s^2 + 2 zeta m wn s + m wn^2 with m = 2.5, wn = 2 pi 8, zeta =
// 0.02.
io::DesignConfig StageConfig(double fs, int budget, double p) {
  const double wn = crone::HzToRadS(8.0), m = 2.5;
  const std::string yaml =
      "plant: { numerator: [1.0], denominator: [" + std::to_string(m) + ", " +
      std::to_string(2.0 * 0.02 * m * wn) + ", " + std::to_string(m * wn * wn) +
      "], delay_s: 1.5e-4 }\n"
      "design: { phase_margin_deg: 45, crossover_hz: 150, lead_corner_hz: 10,\n"
      "          lag_corner_hz: 1500, integrator_corner_hz: 15, lowpass_corner_hz: " +
      std::to_string(std::min(1800.0, fs * 0.45)) +
      ",\n          include_delay_in_design: true }\n"
      "reset: { strategy: lag, gamma: 0.5, p: " +
      std::to_string(p) + " }\nsample_rate_hz: " + std::to_string(fs) +
      "\nlatency_budget_samples: " + std::to_string(budget) + "\n";
  return io::ParseDesignConfig(yaml, "stage.yaml");
}

// The emulator's loop made linear and exact: a 1 fm encoder, no DAC quantisation, no limits.
LoopSetup StageLoop(const io::DesignConfig& config) {
  LoopSetup s;
  s.sample_rate_hz = config.sample_rate_hz;
  s.latency_budget_samples = config.latency_budget_samples;
  s.emulator.plant = *config.plant_model;
  s.emulator.encoder_resolution_m = 1e-15;
  s.encoder.resolution_m = 1e-15;
  s.actuator.dac_bits = 0;
  s.actuator.limit = 1e6;
  s.actuator.slew_per_s = 1e12;
  s.controller.controller = design::DesignController(config).file;
  // The reset designs here are not certified with their delay (the frequency-domain test refuses
  // them); they are identified to compare the describing-function prediction, not to be deployed.
  s.controller.allow_uncertified = true;
  return s;
}

// Lines from 100 to 250 Hz, 2 % apart: the crossover is read off between two of them.
IdentifierParams AroundTheCrossover() {
  IdentifierParams p;
  p.frequencies_hz = crone::LogGrid(100.0, 250.0, 48);
  p.amplitude_m = 1e-7;
  p.settle_cycles = 4;
  p.measure_cycles = 4;
  p.settle_s = 0.05;
  p.measure_s = 0.02;
  p.start_s = 0.0;
  return p;
}

struct Case {
  double fs;
  int budget;
  double p = 1.0;
};
class PredictedMargin : public ::testing::TestWithParam<Case> {};

TEST_P(PredictedMargin, IsTheIdentifiedOneWithinHalfADegree) {
  const auto [fs, budget, p] = GetParam();
  const io::DesignConfig config = StageConfig(fs, budget, p);
  const LoopSetup setup = StageLoop(config);
  const Identification id = IdentifyInProcess(setup, AroundTheCrossover());
  const crone::LoopMargins measured = crone::MarginsFromPoints(id.points);
  ASSERT_TRUE(measured.phase_margin_deg) << "no crossover between 100 and 250 Hz";

  const crone::SampledLoop predicted = PredictedSampledLoop(setup.controller.controller);
  const crone::Margins m =
      crone::ComputeMargins(predicted.AsFunction(), crone::HzToRadS(100.0), crone::HzToRadS(250.0));
  ASSERT_TRUE(m.phase_margin_rad);
  const double pm = crone::RadToDeg(*m.phase_margin_rad);
  EXPECT_NEAR(pm, *measured.phase_margin_deg, 0.5) << fs << " Hz, D = " << budget;
  EXPECT_NEAR(crone::RadSToHz(*m.crossover_rad_s), *measured.crossover_hz, 0.5);

  // The continuous loop (the paper's analysis: no hold, no sections as run, no budget) does not
  // predict it: it is off by more than the hold's w_c T / 2 alone.
  const crone::CroneResetDesign design =
      crone::DesignCroneReset(design::LoopAsDeployed(config).plant, config.design, config.reset);
  const crone::Margins continuous = crone::ComputeMargins(
      crone::OpenLoop(design, config.plant, true), crone::HzToRadS(100.0), crone::HzToRadS(250.0));
  ASSERT_TRUE(continuous.phase_margin_rad);
  const double hold_deg = 360.0 * *measured.crossover_hz / fs / 2.0;
  EXPECT_GT(crone::RadToDeg(*continuous.phase_margin_rad) - *measured.phase_margin_deg,
            0.9 * hold_deg);
}

INSTANTIATE_TEST_SUITE_P(RatesAndBudgets, PredictedMargin,
                         ::testing::Values(Case{4000.0, 0}, Case{4000.0, 1}, Case{10000.0, 0},
                                           Case{10000.0, 2}, Case{4000.0, 1, 0.5},
                                           Case{10000.0, 0, 0.5}));

}  // namespace
}  // namespace crest::studies
