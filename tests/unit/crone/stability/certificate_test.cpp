#include "crone/stability/certificate.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "support/paper.hpp"

namespace crest::crone {
namespace {

Zpk PaperPlant() {
  return Zpk::FromPolynomials(test::paper::kPlantNumerator, test::paper::kPlantDenominator,
                              test::paper::kPlantDelayS);
}

StabilityCertificate Certify(ResetStrategy strategy, double gamma, double p,
                             double gain_factor = 1.0, DelayTreatment delay = {}) {
  Crone1Spec spec;
  spec.gain_factor = gain_factor;
  const CroneResetDesign d =
      DesignCroneReset(Plant::FromModel(PaperPlant()), spec, {strategy, gamma, p});
  return CertifyDesign(d, PaperPlant(), delay);
}

TEST(Certificate, TableILagResetIsCertifiedOnTheDelayFreePlant) {
  // Section V-B: gamma = 0.5, p = 0.5, delay ignored: certified. The paper's beta = -8.99e-12 and
  // P_rho = 0.98 depend on its coordinates; what is invariant: a P exists, and beta = 0 (the
  // paper's beta is zero to 11 digits) is inside the feasible interval in any coordinates.
  const StabilityCertificate c = Certify(ResetStrategy::kLag, 0.5, 0.5);
  ASSERT_TRUE(c.certified()) << c.reason;
  EXPECT_EQ(c.states, 10);  // the paper lists ten eigenvalues of P
  EXPECT_EQ(c.reset_states, 1);
  EXPECT_EQ(c.delay, "ignore");
  EXPECT_GT(c.margin, 1e-6);
  EXPECT_GT(c.p_eigenvalues.minCoeff(), 0.0);
  EXPECT_TRUE(c.verification.passed);
  EXPECT_LT(c.verification.equality_residual, 1e-12);
  EXPECT_GT(c.verification.resets, 50);
  EXPECT_LE(c.verification.worst_reset_increase, 0.0);
  EXPECT_LT(c.verification.worst_flow_increase, 0.0);
  EXPECT_GT(c.p_rho(0, 0), 0.0);
  ASSERT_TRUE(c.frequency_domain.beta_interval);
  const auto [lo, hi] = *c.frequency_domain.beta_interval;
  EXPECT_LT(lo, 0.0);
  EXPECT_GT(hi, 0.0);
  EXPECT_TRUE(c.methods_agree.value_or(false));
}

TEST(Certificate, BaseLoopUnstableWithThirtyTimesTheGain) {
  const StabilityCertificate c = Certify(ResetStrategy::kLag, 0.5, 0.5, 30.0);
  EXPECT_FALSE(c.certified());
  EXPECT_EQ(c.status, CertificateStatus::kBaseUnstable);
  EXPECT_FALSE(c.base_linear_stable);
  EXPECT_GT(c.base_max_real_eigenvalue, 0.0);
  EXPECT_NE(c.reason.find("base linear loop is unstable"), std::string::npos) << c.reason;
}

TEST(Certificate, LmiAndFrequencyDomainAgreeAcrossStrategiesGammaAndP) {
  struct Case {
    ResetStrategy strategy;
    double gamma, p;
    bool certified;
  };
  // Certified and not certified, first-order filter and lag, several gamma and p; both methods
  // must reach the same verdict, and where feasible the same beta range.
  const Case cases[] = {{ResetStrategy::kFirstOrderFilter, 0.0, 0.25, true},
                        {ResetStrategy::kFirstOrderFilter, 0.8, 0.75, true},
                        {ResetStrategy::kLag, 0.5, 0.5, true},
                        {ResetStrategy::kLag, 0.8, 0.25, true},
                        {ResetStrategy::kLag, 0.25, 0.75, true},
                        {ResetStrategy::kLag, 0.5, 0.0, false},
                        {ResetStrategy::kFirstOrderFilter, 0.0, 0.0, false},
                        {ResetStrategy::kIntegrator, 0.5, 0.0, false}};
  for (const Case& k : cases) {
    const StabilityCertificate c = Certify(k.strategy, k.gamma, k.p);
    SCOPED_TRACE(std::string(ToString(k.strategy)) + " gamma " + std::to_string(k.gamma) + " p " +
                 std::to_string(k.p));
    EXPECT_EQ(c.certified(), k.certified) << c.reason;
    ASSERT_TRUE(c.methods_agree.has_value());
    EXPECT_TRUE(*c.methods_agree);
    EXPECT_EQ(c.frequency_domain.beta_interval.has_value(), k.certified);
    if (k.certified) {
      ASSERT_TRUE(c.lmi_beta_interval.has_value());
      const auto [flo, fhi] = *c.frequency_domain.beta_interval;
      const auto [llo, lhi] = *c.lmi_beta_interval;
      // The verified LMI range lies inside the exact interval and, on these delay-free loops,
      // covers most of it (measured 0.94 to 1.00).
      EXPECT_GE(llo, flo - 1e-6 * (fhi - flo));
      EXPECT_LE(lhi, fhi + 1e-6 * (fhi - flo));
      EXPECT_GT(c.lmi_range_coverage.value_or(0.0), 0.9);
      const double ratio = c.beta(0) / c.p_rho(0, 0);
      EXPECT_GT(ratio, flo);
      EXPECT_LT(ratio, fhi);
    } else {
      EXPECT_EQ(c.status, CertificateStatus::kInfeasible);
      EXPECT_NE(c.reason.find("not proven"), std::string::npos);
    }
  }
}

TEST(Certificate, LinearControllersNeedOnlyAStableBaseLoop) {
  for (auto [gamma, p] : {std::pair{0.5, 1.0}, std::pair{1.0, 0.5}}) {
    const StabilityCertificate c = Certify(ResetStrategy::kLag, gamma, p);
    EXPECT_TRUE(c.certified());
    EXPECT_EQ(c.method, "linear");
    EXPECT_EQ(c.reset_states, 0);
  }
}

TEST(Certificate, IntegratorCopiesLeaveANeutralMode) {
  const StabilityCertificate c = Certify(ResetStrategy::kIntegrator, 0.5, 0.5);
  EXPECT_EQ(c.status, CertificateStatus::kBaseUnstable);
  EXPECT_NE(c.reason.find("neutral mode"), std::string::npos) << c.reason;
}

TEST(Certificate, PadeDelayIsReportedAndChangesTheLoop) {
  const StabilityCertificate c = Certify(ResetStrategy::kLag, 0.5, 0.75, 1.0, {2});
  EXPECT_EQ(c.delay, "pade:2");
  EXPECT_EQ(c.states, 12);
  EXPECT_TRUE(c.methods_agree.value_or(false));
}

TEST(Certificate, AWrongLyapunovFunctionFailsVerification) {
  const CroneResetDesign d = DesignCroneReset(Plant::FromModel(PaperPlant()), Crone1Spec{},
                                              {ResetStrategy::kLag, 0.5, 0.5});
  const ResetClosedLoop loop = BuildClosedLoop(d, PaperPlant(), {});
  const StabilityCertificate good = CertifyStability(loop);
  ASSERT_TRUE(good.certified());
  const Eigen::MatrixXd t_inv = good.transform.inverse();
  const Eigen::MatrixXd p = t_inv.transpose() * good.p_scaled * t_inv;
  EXPECT_TRUE(VerifyLyapunovFunction(loop, p, good.beta, good.p_rho).passed);
  // The identity has no H_beta structure and does not decrease along this loop's flow.
  const CertificateVerification bad =
      VerifyLyapunovFunction(loop, Eigen::MatrixXd::Identity(10, 10), Eigen::VectorXd::Zero(1),
                             Eigen::MatrixXd::Identity(1, 1));
  EXPECT_FALSE(bad.passed);
  EXPECT_GT(bad.max_lyapunov_eigenvalue, 0.0);
  // A reset map that expands the reset state breaks the jump condition.
  ResetClosedLoop expanding = loop;
  expanding.reset_matrix(0, 0) = 1.5;
  const CertificateVerification jump = VerifyLyapunovFunction(expanding, p, good.beta, good.p_rho);
  EXPECT_FALSE(jump.passed);
  EXPECT_GT(jump.reset_map_max_eigenvalue, 0.0);
  // And the LMI, which carries the jump condition, finds nothing for it.
  EXPECT_FALSE(CertifyStability(expanding).certified());
}

TEST(Certificate, BalancingIsAnExactSimilarity) {
  const CroneResetDesign d = DesignCroneReset(Plant::FromModel(PaperPlant()), Crone1Spec{},
                                              {ResetStrategy::kLag, 0.5, 0.5});
  const ResetClosedLoop loop = BuildClosedLoop(d, PaperPlant(), {});
  const Eigen::VectorXd s = BalancingScales(loop.A);
  for (int i = 0; i < s.size(); ++i) {
    int e = 0;
    EXPECT_EQ(std::frexp(s(i), &e), 0.5) << "scale " << s(i) << " is not a power of two";
  }
  Eigen::MatrixXd b = loop.A;
  for (int i = 0; i < b.rows(); ++i)
    for (int j = 0; j < b.cols(); ++j) b(i, j) *= s(j) / s(i);
  // Balanced: the largest ratio of row to column norms shrinks.
  auto spread = [](const Eigen::MatrixXd& m) {
    double worst = 1.0;
    for (int i = 0; i < m.rows(); ++i) {
      const double r = m.row(i).lpNorm<1>() - std::abs(m(i, i)),
                   c = m.col(i).lpNorm<1>() - std::abs(m(i, i));
      if (r > 0 && c > 0) worst = std::max(worst, std::max(r / c, c / r));
    }
    return worst;
  };
  EXPECT_LT(spread(b), spread(loop.A) / 100.0);
}

}  // namespace
}  // namespace crest::crone
