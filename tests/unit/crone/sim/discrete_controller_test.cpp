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

// Step forms the output through c A_rho when the reset fires, without waiting for the jump: it must
// be the output of the state it keeps, C x_(k+1) + D e_k, on the paper's two-state lag element (a
// reset matrix that is not the identity), sample by sample through resets and between them.
TEST(DiscreteController, OutputIsTheOutputOfTheKeptStateThroughResets) {
  const DiscreteReset r = Discretize(TableI(), 20000.0).reset;
  ASSERT_EQ(r.order(), 2);
  ASSERT_FALSE(r.reset_matrix.isIdentity());
  DiscreteResetElement element(r);
  int resets = 0;
  for (int k = 0; k < 400; ++k) {
    const double e = std::sin(kTwoPi * k / 37.0) + 0.3 * std::sin(kTwoPi * k / 5.0);
    const double u = element.Step(e);
    resets += element.reset_fired();
    double expected = r.D(0, 0) * e, scale = std::abs(expected);
    for (int i = 0; i < 2; ++i) {
      expected += r.C(0, i) * element.state()[static_cast<size_t>(i)];
      scale += std::abs(r.C(0, i) * element.state()[static_cast<size_t>(i)]);
    }
    ASSERT_NEAR(u, expected, 4e-16 * scale)
        << "k = " << k << ", reset fired " << element.reset_fired();
  }
  EXPECT_GT(resets, 20);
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

namespace crest::crone {
namespace {

// A direct form II transposed cascade, as scipy.signal.sosfilt runs one.
std::vector<double> SosFilter(const std::vector<std::array<double, 6>>& sos,
                              const std::vector<double>& x) {
  std::vector<double> y = x;
  for (const auto& s : sos) {
    double z1 = 0.0, z2 = 0.0;
    for (double& v : y) {
      const double in = v;
      v = s[0] * in + z1;
      z1 = s[1] * in - s[4] * v + z2;
      z2 = s[2] * in - s[5] * v;
    }
  }
  return y;
}

Complex SosResponse(const std::vector<std::array<double, 6>>& sos, double w, double t) {
  const Complex zi = std::polar(1.0, -w * t);
  Complex h = 1.0;
  for (const auto& s : sos)
    h *= (s[0] + s[1] * zi + s[2] * zi * zi) / (1.0 + s[4] * zi + s[5] * zi * zi);
  return h;
}

// The exported sections are the linear controller: its response at every frequency for each reset
// strategy (their base systems have one or two states), and for p = 1 the runtime's output sample
// for sample.
TEST(DiscreteController, LinearSectionsAreTheLinearController) {
  const Plant plant = Plant::FromModel(Zpk::FromPolynomials(
      test::paper::kPlantNumerator, test::paper::kPlantDenominator, test::paper::kPlantDelayS));
  for (const ResetStrategy strategy :
       {ResetStrategy::kIntegrator, ResetStrategy::kFirstOrderFilter, ResetStrategy::kLag}) {
    const DiscreteController c =
        Discretize(DesignCroneReset(plant, Crone1Spec{}, {strategy, 0.5, 1.0}), 20000.0);
    const auto sos = LinearSections(c);
    ASSERT_EQ(sos.size(), c.nonreset.sections.size() + 1) << ToString(strategy);
    for (const double hz : {0.1, 1.0, 10.0, 100.0, 1000.0, 9000.0}) {
      const double w = HzToRadS(hz);
      // Near z = 1 (the integrators' poles: two of them with the integrator strategy) both ways of
      // evaluating lose digits as 1/(w T)^2; elsewhere they agree to rounding.
      const double wt = w * c.sample_time_s();
      EXPECT_NEAR(std::abs(SosResponse(sos, w, c.sample_time_s()) / LinearResponse(c, w) - 1.0),
                  0.0, 1e-11 + 1e-14 / (wt * wt))
          << ToString(strategy) << " at " << hz << " Hz";
    }
    DiscreteResetController runtime(c);
    std::vector<double> e(4000), u;
    for (size_t k = 0; k < e.size(); ++k)
      e[k] = 1e-7 * (std::sin(0.013 * static_cast<double>(k)) +
                     0.3 * std::cos(0.7 * static_cast<double>(k)));
    for (const double v : e) u.push_back(runtime.Step(v));
    const std::vector<double> filtered = SosFilter(sos, e);
    double worst = 0.0, scale = 0.0;
    for (size_t k = 0; k < u.size(); ++k) {
      worst = std::max(worst, std::abs(filtered[k] - u[k]));
      scale = std::max(scale, std::abs(u[k]));
    }
    EXPECT_LT(worst, 1e-10 * scale) << ToString(strategy);
  }
}

}  // namespace
}  // namespace crest::crone
