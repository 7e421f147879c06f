#include "crone/df/describing_function.hpp"

#include <gtest/gtest.h>

#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

StateSpace One(double a, double b, double c, double d) {
  return {Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b),
          Eigen::MatrixXd::Constant(1, 1, c), Eigen::MatrixXd::Constant(1, 1, d)};
}

const StateSpace kIntegrator = One(0.0, 1.0, 1.0, 0.0);

// eq. (thetad) exactly as printed, with Guo's Gamma_D = Delta_D^-1 A_rho Delta Lambda^-1: an
// independent implementation of what ThetaD computes in simplified form.
Eigen::MatrixXd ThetaDLiteral(const ResetSystem& r, double w) {
  const int n = r.order();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd& A = r.base.A;
  const Eigen::MatrixXd E = (A * (kPi / w)).exp();
  const Eigen::MatrixXd lambda = w * w * I + A * A;
  const Eigen::MatrixXd delta = I + E;
  const Eigen::MatrixXd delta_d = I + r.reset_matrix * E;
  const Eigen::MatrixXd gamma_d = delta_d.inverse() * r.reset_matrix * delta * lambda.inverse();
  return -(2.0 * w * w / kPi) * delta * (gamma_d - lambda.inverse());
}

TEST(DescribingFunction, CleggIntegrator) {
  const ResetSystem clegg = PartialReset(kIntegrator, 0.0);
  for (double w : {0.1, 1.0, 50.0, 1e4}) {
    const Complex n = DescribingFunction(clegg, w);
    EXPECT_NEAR(RadToDeg(PhaseLeadRad(clegg, w)), 51.854, 5e-4);  // atan(4/pi)
    EXPECT_NEAR(RadToDeg(std::atan(4.0 / kPi)), 51.854, 5e-4);
    EXPECT_NEAR(std::abs(n) * w, 1.61899, 5e-6);  // sqrt(1 + 16/pi^2)
    EXPECT_NEAR(std::abs(n) * w, std::sqrt(1.0 + 16.0 / (kPi * kPi)), 1e-12);
  }
}

TEST(DescribingFunction, PartialResetIntegratorMatchesThePaperNumbers) {
  // atan(4 (1 - gamma) / (pi (1 + gamma))): 40.33, 23.00, 8.05 deg.
  const std::pair<double, double> cases[] = {{0.2, 40.33}, {0.5, 23.00}, {0.8, 8.05}};
  for (auto [gamma, degrees] : cases) {
    const double lead = RadToDeg(PhaseLeadRad(PartialReset(kIntegrator, gamma), 7.0));
    EXPECT_NEAR(lead, degrees, 0.005) << "gamma = " << gamma;
  }
}

TEST(DescribingFunction, IntegratorWithPMatchesEqPhiint) {
  for (double gamma : {0.0, 0.3, 0.5, 0.9}) {
    for (double p : {0.0, 0.25, 0.5, 0.75, 1.0}) {
      const ResetSystem r = ConvexReset(One(0.0, 2.0, 3.0, 0.0), gamma, p);
      EXPECT_NEAR(PhaseLeadRad(r, 11.0), closed_form::IntegratorPhaseLeadRad(p, gamma), 1e-12)
          << "gamma = " << gamma << ", p = " << p;
    }
  }
}

TEST(DescribingFunction, FirstOrderElementMatchesEqPhilagForEveryPAndGamma) {
  const double wb = 2.0 * kPi * 12.5;
  for (double gamma : {0.0, 0.5, 0.8}) {
    for (double p : {0.0, 0.3, 0.5, 1.0}) {
      const ResetSystem r = ConvexReset(One(-wb, wb, 1.0, 0.0), gamma, p);
      for (double hz : {1.0, 12.5, 100.0, 2000.0}) {
        const double w = 2.0 * kPi * hz;
        EXPECT_NEAR(PhaseLeadRad(r, w), closed_form::FirstOrderPhaseLeadRad(w, p, gamma, wb),
                    1e-12);
        // The scalar Theta_D of the closed form is the 1x1 matrix of the general formula.
        EXPECT_NEAR(ThetaD(PartialReset(One(-wb, wb, 1.0, 0.0), gamma), w)(0, 0),
                    closed_form::ThetaDFirstOrder(gamma, w, wb), 1e-12);
      }
    }
  }
}

TEST(DescribingFunction, LagElementMatchesEqPhillExactlyForPZeroAndOne) {
  const double wb = 2.0 * kPi * 12.5, wh = 2.0 * kPi * 800.0;
  const StateSpace lag = One(-wb, wb, 1.0 - wb / wh, wb / wh);
  for (double gamma : {0.0, 0.5}) {
    for (double p : {0.0, 1.0}) {
      const ResetSystem r = ConvexReset(lag, gamma, p);
      for (double hz : {2.0, 100.0, 1000.0}) {
        const double w = 2.0 * kPi * hz;
        EXPECT_NEAR(PhaseLeadRad(r, w), closed_form::LagPhaseLeadRad(w, p, gamma, wb, wh), 1e-12);
      }
    }
  }
}

TEST(DescribingFunction, LagClosedFormIsOnlyApproximateForIntermediateP) {
  // The exact lead of the lag element is atan((1-p) T k / (1 + y^2 + (1-p) T k y)), k = 1 - wb/wh,
  // y = w/wh, T = Theta_D; eq. (phill) prints T instead of (1-p) T in the last term.
  const double wb = 2.0 * kPi * 12.5, wh = 2.0 * kPi * 800.0, w = 2.0 * kPi * 100.0;
  const double p = 0.5, gamma = 0.5;
  const ResetSystem r = ConvexReset(One(-wb, wb, 1.0 - wb / wh, wb / wh), gamma, p);
  const double t = closed_form::ThetaDFirstOrder(gamma, w, wb), k = 1.0 - wb / wh, y = w / wh;
  const double exact = std::atan((1 - p) * t * k / (1 + y * y + (1 - p) * t * k * y));
  EXPECT_NEAR(PhaseLeadRad(r, w), exact, 1e-12);
  const double printed = closed_form::LagPhaseLeadRad(w, p, gamma, wb, wh);
  // Table I at the crossover: 10.526 deg (general) against 10.292 deg (printed form).
  EXPECT_NEAR(RadToDeg(PhaseLeadRad(r, w)), 10.5257, 1e-3);
  EXPECT_NEAR(RadToDeg(printed), 10.2919, 1e-4);
}

TEST(DescribingFunction, SimplifiedThetaEqualsTheLiteralFormula) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 1 + trial % 4;
    // A stable base: -(M M' + 0.5 I) scaled, plus a skew part for complex modes.
    Eigen::MatrixXd m(n, n), s(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        m(i, j) = u(rng);
        s(i, j) = u(rng);
      }
    const Eigen::MatrixXd a = -50.0 * (m * m.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n)) +
                              30.0 * (s - s.transpose());
    Eigen::MatrixXd rho(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) rho(i, j) = 0.4 * u(rng);
    const ResetSystem r{{a, Eigen::MatrixXd::Random(n, 1), Eigen::MatrixXd::Random(1, n),
                         Eigen::MatrixXd::Random(1, 1)},
                        rho};
    for (double w : {3.0, 40.0, 700.0}) {
      const Eigen::MatrixXd literal = ThetaDLiteral(r, w);
      EXPECT_LT((ThetaD(r, w) - literal).norm(), 1e-10 * std::max(1.0, literal.norm()));
    }
  }
}

TEST(DescribingFunction, NoResetIsTheLinearResponse) {
  const double wb = 100.0;
  const ResetSystem r = PartialReset(One(-wb, wb, 1.0, 0.2), 1.0);
  for (double w : {1.0, 100.0, 1e4}) {
    EXPECT_EQ(ThetaD(r, w).norm(), 0.0);
    EXPECT_NEAR(std::abs(DescribingFunction(r, w) - r.base.Evaluate(w)), 0.0, 1e-15);
    const auto h = Harmonics(r, w, 7);
    for (size_t i = 1; i < h.size(); ++i) EXPECT_EQ(std::abs(h[i].h), 0.0);
  }
}

TEST(DescribingFunction, CleggHarmonicsFollowTheSquareWaveDeviation) {
  // Independent derivation: driven by sin(w t) and reset at every zero crossing, the Clegg
  // integrator restarts from 0 each half period, so x(t) = -cos(w t)/w + sq(t)/w with sq the unit
  // square wave, (4/pi) sum_odd sin(n w t)/n. Hence H_1 = (4/pi - j)/w and |H_n| = 4/(pi n w).
  const ResetSystem clegg = PartialReset(kIntegrator, 0.0);
  const double w = 3.0;
  const auto h = Harmonics(clegg, w, 9);
  ASSERT_EQ(h.size(), 5u);
  EXPECT_NEAR(std::abs(h[0].h - Complex(4.0 / kPi, -1.0) / w), 0.0, 1e-14);
  for (const Harmonic& x : h) {
    if (x.n == 1) continue;
    EXPECT_NEAR(std::arg(x.h), 0.0, 1e-12);  // in phase with sin(n w t)
    EXPECT_NEAR(std::abs(x.h), 4.0 / (kPi * x.n * w), 1e-12) << "n = " << x.n;
  }
}

TEST(DescribingFunction, BadInput) {
  const ResetSystem unstable = PartialReset(One(5.0, 1.0, 1.0, 0.0), 0.0);
  EXPECT_THROW(DescribingFunction(unstable, 1.0), InvalidSpec);
  EXPECT_THROW(DescribingFunction(PartialReset(kIntegrator, 0.0), 0.0), InvalidSpec);
  EXPECT_THROW(DescribingFunction(PartialReset(kIntegrator, 0.0), NAN), InvalidSpec);
  ResetSystem mismatched = PartialReset(kIntegrator, 0.0);
  mismatched.reset_matrix = Eigen::MatrixXd::Zero(2, 2);
  EXPECT_THROW(DescribingFunction(mismatched, 1.0), InvalidSpec);
  EXPECT_THROW(Harmonics(PartialReset(kIntegrator, 0.0), 1.0, 0), InvalidSpec);
}

}  // namespace
}  // namespace crest::crone
