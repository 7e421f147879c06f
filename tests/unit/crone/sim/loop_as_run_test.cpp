// The loop as it runs (crone::SampledLoop) against a second algorithm: the same controller and
// plant stepped in the time domain, open loop, with a sine at the controller's input, and the
// fundamental of the plant's output read off whole periods. A stage other than the paper's (2.5 kg
// on flexures, 8 Hz, damping 0.02, 150 us delay, crossover 150 Hz), at 4 kHz and 10 kHz, with and
// without a latency budget.
#include "crone/sim/loop_as_run.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <numbers>

#include "crone/sim/harmonics.hpp"

namespace crest::crone {
namespace {

constexpr double kMassKg = 2.5, kModeHz = 8.0, kDamping = 0.02, kDelayS = 150e-6;

// 1 / (m s^2 + 2 zeta m wn s + m wn^2) with the delay plus the latency budget.
Zpk Stage(double extra_delay_s = 0.0) {
  const double wn = HzToRadS(kModeHz);
  return Zpk::FromPolynomials({1.0}, {kMassKg, 2.0 * kDamping * kMassKg * wn, kMassKg * wn * wn},
                              kDelayS + extra_delay_s);
}

Crone1Spec StageSpec(double sample_rate_hz) {
  Crone1Spec s;
  s.phase_margin_deg = 45.0;
  s.crossover_hz = 150.0;
  s.lead_corner_hz = 10.0;
  s.lag_corner_hz = 1500.0;
  s.integrator_corner_hz = 15.0;
  s.lowpass_corner_hz = std::min(1800.0, sample_rate_hz * 0.45);
  s.include_delay_in_design = true;
  return s;
}

CroneResetDesign StageDesign(double fs, double p, int budget) {
  ResetSpec r;
  r.strategy = ResetStrategy::kLag;
  r.gamma = 0.5;
  r.p = p;
  return DesignCroneReset(Plant::FromModel(Stage(budget / fs)), StageSpec(fs), r);
}

// The open loop stepped sample by sample: e_k = sin(2 pi k / period) into the controller, its
// output held D samples (the budget) into the plant emulator's discretisation, y_k read before the
// step; the fundamentals of u and y over `cycles` periods after `skip` samples, over e's.
struct OpenLoopRun {
  Complex controller, loop;
};
OpenLoopRun RunOpenLoop(const DiscreteController& dc, int budget, int period, int skip,
                        int cycles) {
  DiscreteResetController c(dc);
  DiscretePlant plant(Stage(), dc.sample_time_s());
  std::deque<double> pipe(budget, 0.0);
  std::vector<double> e_rec, u_rec, y_rec;
  for (int k = 0; k < skip + period * cycles; ++k) {
    const double e = std::sin(2.0 * std::numbers::pi * k / period);
    const double y = plant.Output();
    const double u = c.Step(e);
    pipe.push_back(u);
    plant.Step(pipe.front());
    pipe.pop_front();
    if (k >= skip) e_rec.push_back(e), u_rec.push_back(u), y_rec.push_back(y);
  }
  const Complex e1 = SineAmplitude(e_rec, cycles, 1);
  return {SineAmplitude(u_rec, cycles, 1) / e1, SineAmplitude(y_rec, cycles, 1) / e1};
}

struct Case {
  double fs;
  int budget;
};
class SampledLoopCase : public ::testing::TestWithParam<Case> {};

// A linear controller (p = 1): the model is exact, so the time-domain loop agrees to rounding.
TEST_P(SampledLoopCase, TheLinearLoopEqualsTheLoopSteppedInTime) {
  const auto [fs, budget] = GetParam();
  const CroneResetDesign d = StageDesign(fs, 1.0, budget);
  const DiscreteController dc = Discretize(d, fs);
  const SampledLoop loop(dc, d.nonreset, Plant::FromModel(Stage(budget / fs)));
  EXPECT_FALSE(loop.resets());
  // Periods from 4 Hz-ish to just below Nyquist (3 samples a period).
  for (const int period : {1000, 100, 27, 9, 3}) {
    const double w = 2.0 * std::numbers::pi * fs / period;
    const OpenLoopRun run = RunOpenLoop(dc, budget, period, 40 * static_cast<int>(fs), 20);
    const LoopPoint l = loop(w);
    EXPECT_LT(std::abs(run.loop / l.value - 1.0), 1e-6)
        << fs << " Hz, D = " << budget << ", period " << period;
    // The continuous phase is the phase of the value, whole turns aside.
    const double turns = (l.phase_rad - std::arg(l.value)) / (2.0 * kPi);
    EXPECT_NEAR(turns, std::round(turns), 1e-9) << period;
  }
}

// A resetting controller: the model is the describing function of Sigma*_r over its base applied
// to the sampled base. Against the sampled reset element's own first harmonic (the lag reset of
// the design, gamma = p = 0.5) it holds within 0.06 dB and 1 deg up to twice the crossover
// (measured at 4 kHz: 0.037 dB and 0.27 deg at the 150 Hz crossover, 0.046 dB and 0.89 deg at 300
// Hz; at 10 kHz 0.006 dB and 0.04 deg, 0.025 dB and 0.20 deg), and departs further towards Nyquist,
// where the element resets only at sample instants (at fs / 10 and fs / 5: up to 0.33 dB and 3.9
// deg). Without the describing-function ratio the error at the crossover would be the whole reset
// phase lead (about 10 deg).
TEST_P(SampledLoopCase, TheResetControllersFirstHarmonicIsItsDfForm) {
  const auto [fs, budget] = GetParam();
  const CroneResetDesign d = StageDesign(fs, 0.5, budget);
  const DiscreteController dc = Discretize(d, fs);
  const SampledLoop loop(dc, d.nonreset, Plant::FromModel(Stage(budget / fs)));
  EXPECT_TRUE(loop.resets());
  for (const double f : {10.0, 30.0, 80.0, 150.0, 300.0, fs / 10.0, fs / 5.0}) {
    const int period = static_cast<int>(std::round(fs / f));
    const OpenLoopRun run = RunOpenLoop(dc, budget, period, 40 * static_cast<int>(fs), 20);
    const Complex ratio =
        run.controller / loop.Controller(2.0 * std::numbers::pi * fs / period).value;
    const bool near_crossover = f <= 300.0;
    EXPECT_LT(std::abs(20.0 * std::log10(std::abs(ratio))), near_crossover ? 0.06 : 0.4) << f;
    EXPECT_LT(std::abs(RadToDeg(std::arg(ratio))), near_crossover ? 1.0 : 4.5) << f;
  }
}

INSTANTIATE_TEST_SUITE_P(RatesAndBudgets, SampledLoopCase,
                         ::testing::Values(Case{4000.0, 0}, Case{4000.0, 1}, Case{10000.0, 0},
                                           Case{10000.0, 2}));

// The phase is continuous over the whole band up to Nyquist: no step between neighbouring points
// of a fine grid (4000 over 3.3 decades) is more than 10 deg (a lost turn would be 360; the
// steepest true step, where the Tustin-warped low-pass nears Nyquist, is 5.4 deg), and it falls
// with frequency as the hold and the delays make it (below -270 deg at Nyquist).
TEST(SampledLoop, ThePhaseIsContinuousUpToNyquist) {
  const double fs = 4000.0;
  const CroneResetDesign d = StageDesign(fs, 0.5, 1);
  const SampledLoop loop(Discretize(d, fs), d.nonreset, Plant::FromModel(Stage(1.0 / fs)));
  double previous = loop(HzToRadS(1.0)).phase_rad;
  const int n = 4000;
  for (int i = 1; i <= n; ++i) {
    const double w = HzToRadS(1.0) * std::pow(BelowNyquistRadS(fs) / HzToRadS(1.0), double(i) / n);
    const double phase = loop(w).phase_rad;
    EXPECT_LT(std::abs(phase - previous), DegToRad(10.0)) << RadSToHz(w) << " Hz";
    previous = phase;
  }
  EXPECT_LT(RadToDeg(previous), -270.0);
}

// What the continuous analysis leaves out shows in the margins: at 4 kHz with one sample of
// budget, the loop as run has less phase margin than the continuous one by about the hold's
// w_c T / 2 and the budget's w_c T at its crossover (6.75 deg and 13.5 deg at 150 Hz), give or take
// the sections' Tustin warping.
TEST(SampledDesign, TheMarginsAsRunLoseTheHoldAndTheBudget) {
  const double fs = 4000.0;
  const int budget = 1;
  const CroneResetDesign d = StageDesign(fs, 1.0, budget);
  const SampledDesignAnalysis a = AnalyzeSampledDesign(
      d, Plant::FromModel(Stage()), Plant::FromModel(Stage(budget / fs)), fs, std::nullopt, budget);
  ASSERT_TRUE(a.margins.phase_margin_rad && a.continuous.margins.phase_margin_rad);
  const double lost =
      RadToDeg(*a.continuous.margins.phase_margin_rad - *a.margins.phase_margin_rad);
  const double wc = *a.margins.crossover_rad_s;
  const double hold_and_budget = RadToDeg(wc / fs / 2.0 + wc * budget / fs);
  EXPECT_GT(lost, hold_and_budget - 3.0);
  EXPECT_LT(lost, hold_and_budget + 3.0);
  EXPECT_NEAR(a.band_rad_s.second, kPi * fs, kPi * fs * 1e-8);
  EXPECT_EQ(a.latency_budget_samples, 1);
  EXPECT_NEAR(a.loop_delay_s, kDelayS + 1.0 / fs, 1e-15);
}

}  // namespace
}  // namespace crest::crone
