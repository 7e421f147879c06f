#include "crone/sim/discrete_controller.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "crone/sim/harmonics.hpp"
#include "support/alloc_counter.hpp"
#include "support/paper.hpp"

namespace crest::crone {
namespace {

CroneResetDesign TableI(double p = 0.5) {
  const Plant plant = Plant::FromModel(Zpk::FromPolynomials(
      test::paper::kPlantNumerator, test::paper::kPlantDenominator, test::paper::kPlantDelayS));
  return DesignCroneReset(plant, Crone1Spec{}, {ResetStrategy::kLag, 0.5, p});
}

// Steady-state complex amplitude of a discrete system driven by sin(2 pi k / per_period).
template <typename StepFn>
Complex SineResponse(StepFn&& step, int per_period, int periods_settle, int periods_measure) {
  std::vector<double> y;
  for (int k = 0; k < per_period * (periods_settle + periods_measure); ++k) {
    const double v = step(std::sin(kTwoPi * (k % per_period) / per_period));
    if (k >= per_period * periods_settle) y.push_back(v);
  }
  return SineAmplitude(y, periods_measure, 1);
}

TEST(DiscreteController, LinearControllerFollowsItsTustinTransferFunction) {
  const CroneResetDesign d = TableI(1.0);
  const double rate = 20000.0;
  const DiscreteController c = Discretize(d, rate);
  DiscreteResetController runtime(c);
  const double w = HzToRadS(rate / 400.0);  // 50 Hz: 400 samples per period
  const Complex measured = SineResponse([&](double e) { return runtime.Step(e); }, 400, 60, 4);
  // Expected: the continuous controller at the Tustin-warped frequency.
  const double warped = 2.0 * rate * std::tan(w / (2.0 * rate));
  const Complex expected = d.nonreset.Evaluate(warped) * d.reset.base.Evaluate(warped);
  EXPECT_NEAR(std::abs(measured / expected - 1.0), 0.0, 1e-6);
}

TEST(DiscreteController, ResetFiresOnSignChangeOrZeroOnly) {
  const CroneResetDesign d = TableI();
  DiscreteResetController runtime(Discretize(d, 20000.0));
  const std::pair<double, bool> steps[] = {
      {1.0, false}, {0.5, false}, {-0.1, true}, {-0.2, false},    {0.0, true},
      {0.3, false}, {0.0, true},  {0.0, true},  {-1e-300, false}, {1e-300, true}};
  for (auto [e, fires] : steps) {
    runtime.Step(e);
    EXPECT_EQ(runtime.reset_fired(), fires) << "e = " << e;
  }
}

TEST(DiscreteController, ResetMultipliesTheStateByTheResetMatrixBeforeTheOutput) {
  const StateSpace base{Eigen::MatrixXd{{0.0}}, Eigen::MatrixXd{{1.0}}, Eigen::MatrixXd{{1.0}},
                        Eigen::MatrixXd{{0.0}}};
  DiscreteResetElement element(DiscretizeReset(PartialReset(base, 0.25), 0.1));
  // Trapezoid: x_k = x_(k-1) + 0.05 (e_(k-1) + e_k).
  EXPECT_NEAR(element.Step(1.0), 0.05, 1e-15);
  EXPECT_NEAR(element.Step(1.0), 0.15, 1e-15);
  EXPECT_NEAR(element.Step(-1.0), 0.25 * 0.15, 1e-15);  // reset: 0.15 + 0 then times gamma
}

TEST(DiscreteController, StepDoesNotAllocate) {
  const DiscreteController c = Discretize(TableI(), 20000.0);
  DiscreteResetController runtime(c);
  const DiscreteController update = WithResetFractions(c, 0.2, 0.1);
  test::AllocationScope scope;
  double sum = 0.0;
  for (int k = 0; k < 10000; ++k) sum += runtime.Step(std::sin(0.01 * k));
  EXPECT_TRUE(runtime.UpdateReset(update.reset));
  for (int k = 0; k < 100; ++k) sum += runtime.Step(std::sin(0.01 * k));
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(DiscreteController, LiveFractionUpdateKeepsTheStates) {
  const DiscreteController c = Discretize(TableI(), 20000.0);
  const DiscreteController u = WithResetFractions(c, 0.5, 0.0);
  EXPECT_EQ(u.p, 0.0);
  EXPECT_TRUE(u.reset.Ad.isApprox(c.reset.Ad));
  EXPECT_FALSE(u.reset.C.isApprox(c.reset.C));
  DiscreteResetElement a(c.reset), b(c.reset);
  for (int k = 0; k < 500; ++k) {
    a.Step(std::sin(0.02 * k));
    b.Step(std::sin(0.02 * k));
  }
  ASSERT_TRUE(b.UpdateMatrices(u.reset));
  EXPECT_EQ(a.state(), b.state());
  const DiscreteReset wrong = DiscretizeReset(PartialReset(c.reset_base, 0.5), 5e-5);
  EXPECT_FALSE(b.UpdateMatrices(wrong));  // one state instead of two: refused, nothing changed
}

TEST(DiscreteController, BadRatesAreRejected) {
  const CroneResetDesign d = TableI();
  EXPECT_THROW(Discretize(d, 0.0), InvalidSpec);
  EXPECT_THROW(Discretize(d, 2000.0), InvalidSpec);  // lowpass corner 1200 Hz above Nyquist
  EXPECT_THROW(Discretize(d, 20000.0, 15000.0), InvalidSpec);
}

}  // namespace
}  // namespace crest::crone
