// The describing function and its harmonics (general matrix formula) against the first harmonics
// of a time-domain simulation of the same element driven by a sine, in steady state.
//
// The simulation is the project's discrete reset element (trapezoidal integration, reset when the
// sampled error changes sign or is zero). The samples hit e = 0 exactly at the zero crossings of
// the sine, and the element is prewarped at the test frequency, so its linear part is exact and
// what remains is the trapezoidal error on the reset transients, O((a h)^2). The output jumps at
// every reset; at those samples the record holds the mean of the values before and after the
// jump (the trapezoidal rule for a periodic function with a jump), otherwise the DFT would be
// biased by about jump/N.

#include <gtest/gtest.h>

#include "crone/design/crone1.hpp"
#include "crone/df/describing_function.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "crone/sim/harmonics.hpp"

namespace crest::crone {
namespace {

struct Case {
  const char* name;
  ResetStrategy strategy;
};

struct Measured {
  Complex h1, h3, h5;
};

Measured Simulate(const ResetSystem& system, double w, double decay_rad_s) {
  constexpr int kPerPeriod = 2048;
  const double period_s = kTwoPi / w;
  const double t = period_s / kPerPeriod;
  const DiscreteReset d = DiscretizeReset(system, t, w);
  DiscreteResetElement element(d);
  // Long enough for the linear copy's transient (time constant 1/decay) to fall below 1e-7; an
  // integrator base (decay 0) keeps only a DC offset, which no harmonic sees.
  const int settle =
      20 + (decay_rad_s > 0.0 ? static_cast<int>(std::ceil(16.0 / decay_rad_s / period_s)) : 0);
  constexpr int kMeasure = 8;
  std::vector<double> y;
  y.reserve(kPerPeriod * kMeasure);
  double e_prev = 0.0;
  for (long k = 0; k < static_cast<long>(kPerPeriod) * (settle + kMeasure); ++k) {
    const long phase = k % kPerPeriod;
    const double e = (phase % (kPerPeriod / 2) == 0)
                         ? 0.0
                         : std::sin(kTwoPi * static_cast<double>(phase) / kPerPeriod);
    // The output the element would give without resetting at this sample.
    const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(element.state().data(), d.order());
    const Eigen::VectorXd x_before = d.Ad * x + d.Bd * (e_prev + e);
    const double u_before = (d.C * x_before)(0, 0) + d.D(0, 0) * e;
    double u = element.Step(e);
    if (element.reset_fired()) u = 0.5 * (u + u_before);
    e_prev = e;
    if (k >= static_cast<long>(kPerPeriod) * settle) y.push_back(u);
  }
  return {SineAmplitude(y, kMeasure, 1), SineAmplitude(y, kMeasure, 3),
          SineAmplitude(y, kMeasure, 5)};
}

TEST(DfVsSimulation, FundamentalAndHarmonicsAgree) {
  const Crone1Spec spec;  // Table I corners
  const Case cases[] = {{"integrator", ResetStrategy::kIntegrator},
                        {"fof", ResetStrategy::kFirstOrderFilter},
                        {"lag", ResetStrategy::kLag}};
  for (const Case& c : cases) {
    const StateSpace base = ResetBase(c.strategy, spec);
    const double decay = -base.A(0, 0);
    for (double gamma : {0.0, 0.5, 0.8}) {
      for (double p : {0.0, 0.5}) {
        const ResetSystem system = ConvexReset(base, gamma, p);
        for (double hz : {5.0, 100.0, 1000.0}) {
          const double w = HzToRadS(hz);
          const Measured m = Simulate(system, w, decay);
          const auto h = Harmonics(system, w, 5);
          SCOPED_TRACE(std::string(c.name) + " gamma " + std::to_string(gamma) + " p " +
                       std::to_string(p) + " at " + std::to_string(hz) + " Hz");
          // Issue tolerance: 0.1 deg and 0.1 %.
          EXPECT_NEAR(RadToDeg(std::arg(m.h1 / h[0].h)), 0.0, 0.1);
          EXPECT_NEAR(std::abs(m.h1) / std::abs(h[0].h), 1.0, 1e-3);
          // Measured: at most 1.9e-6 (the O(h^2) integration error at 2048 samples per period).
          EXPECT_NEAR(std::abs(m.h1 / h[0].h - 1.0), 0.0, 5e-6);
          // Odd harmonics, relative to the fundamental.
          EXPECT_NEAR(std::abs(m.h3 - h[1].h) / std::abs(h[0].h), 0.0, 5e-6);
          EXPECT_NEAR(std::abs(m.h5 - h[2].h) / std::abs(h[0].h), 0.0, 5e-6);
        }
      }
    }
  }
}

}  // namespace
}  // namespace crest::crone
