// The plant emulator's model against closed forms: the exact sampled response of the paper's
// stage to a held step and to a one-sample pulse, with the delay a whole number of samples
// (250 us at 20 kHz) and with a fractional part (250 us at 7 kHz = 1.75 samples).
#include "crone/sim/discrete_plant.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/errors.hpp"
#include "support/alloc_counter.hpp"
#include "support/paper.hpp"

namespace crest::crone {
namespace {

Zpk PaperPlant(double delay_s = test::paper::kPlantDelayS) {
  return Zpk::FromPolynomials(test::paper::kPlantNumerator, test::paper::kPlantDenominator,
                              delay_s);
}

// The continuous step response of eq. (plant) without delay, from its own closed form:
// K (1 - e^(-zeta wn t) (cos wd t + zeta / sqrt(1 - zeta^2) sin wd t)).
double PaperStep(double t) {
  if (t <= 0.0) return 0.0;
  const double m = 0.5718, c = 0.95, k = 146.3, b = 0.5474;
  const double wn = std::sqrt(k / m), zeta = c / (2.0 * std::sqrt(k * m)),
               wd = wn * std::sqrt(1.0 - zeta * zeta);
  return b / k *
         (1.0 - std::exp(-zeta * wn * t) *
                    (std::cos(wd * t) + zeta / std::sqrt(1.0 - zeta * zeta) * std::sin(wd * t)));
}

struct Case {
  double fs;
  int delay_samples;
  double fraction;
};

class DiscretePlantDelay : public ::testing::TestWithParam<Case> {};

TEST_P(DiscretePlantDelay, HeldStepIsTheSampledContinuousResponse) {
  const Case c = GetParam();
  DiscretePlant plant(PaperPlant(), 1.0 / c.fs);
  EXPECT_EQ(plant.delay_samples(), c.delay_samples);
  EXPECT_NEAR(plant.delay_fraction(), c.fraction, 1e-9);
  double worst = 0.0;
  for (int k = 0; k < 4000; ++k) {
    const double expected = PaperStep(k / c.fs - test::paper::kPlantDelayS);
    worst = std::max(worst, std::abs(plant.Output() - expected));
    plant.Step(1.0);
  }
  // The step response peaks near 5.7e-3: this is agreement to ~1e-13 relative.
  EXPECT_LT(worst, 1e-15);
}

TEST_P(DiscretePlantDelay, OneSamplePulseIsTheDifferenceOfTwoShiftedSteps) {
  const Case c = GetParam();
  DiscretePlant plant(PaperPlant(), 1.0 / c.fs);
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k / c.fs - test::paper::kPlantDelayS;
    const double expected = PaperStep(t) - PaperStep(t - 1.0 / c.fs);
    worst = std::max(worst, std::abs(plant.Output() - expected));
    plant.Step(k == 0 ? 1.0 : 0.0);
  }
  EXPECT_LT(worst, 1e-16);
}

TEST_P(DiscretePlantDelay, RunningAheadOfTheInputsGivesStepsOwnBits) {
  const Case c = GetParam();
  DiscretePlant step(PaperPlant(), 1.0 / c.fs), ahead(PaperPlant(), 1.0 / c.fs);
  auto u = [](int k) { return std::sin(0.01 * k) + (k % 7 == 0 ? 0.5 : 0.0); };
  // ahead advances as far as the delay lets it before each input arrives.
  std::vector<double> y_ahead{ahead.Output()};
  int pushed = 0;
  int64_t lead = 0;
  while (y_ahead.size() < 3000) {
    while (ahead.CanAdvance()) {
      ahead.Advance();
      y_ahead.push_back(ahead.Output());
    }
    lead = std::max(lead, static_cast<int64_t>(ahead.k()) - pushed);
    ahead.PushInput(u(pushed++));
  }
  EXPECT_EQ(lead, c.delay_samples);  // x_(k+1) needs u_(k-d): d samples of lead
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(step.Output(), y_ahead[static_cast<size_t>(k)]) << "sample " << k;
    step.Step(u(k));
  }
}

INSTANTIATE_TEST_SUITE_P(PaperDelay, DiscretePlantDelay,
                         ::testing::Values(Case{20000.0, 5, 0.0}, Case{7000.0, 1, 0.75},
                                           Case{3000.0, 0, 0.75}),
                         [](const auto& param_info) {
                           return "fs" + std::to_string(static_cast<int>(param_info.param.fs));
                         });

TEST(DiscretePlant, StepDoesNotAllocate) {
  DiscretePlant plant(PaperPlant(), 1.0 / 20000.0);
  test::AllocationScope scope;
  for (int k = 0; k < 1000; ++k) plant.Step(std::sin(0.1 * k));
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(DiscretePlant, BadPlantsAreRefused) {
  EXPECT_THROW(DiscretePlant(Zpk(1.0, {Complex(-1.0, 0.0)}, {Complex(-2.0, 0.0)}), 1e-4),
               InvalidSpec);                                         // biproper
  EXPECT_THROW(DiscretePlant(Zpk(1.0, {}, {}), 1e-4), InvalidSpec);  // static
  EXPECT_THROW(DiscretePlant(PaperPlant(), 0.0), InvalidSpec);
  EXPECT_THROW(DiscretePlant(PaperPlant(), std::nan("")), InvalidSpec);
}

}  // namespace
}  // namespace crest::crone
