// A controller file's certificate is checked against the coefficients the file carries, never
// believed (design::VerifyCertificate): an untouched file verifies; a coefficient edited after the
// design, a certificate copied onto another loop and a bare "certified": true are refused, each
// naming what differs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "design/controller_design.hpp"
#include "io/design_config.hpp"
#include "support/measurement.hpp"
#include "support/paper.hpp"

namespace crest::design {
namespace {

io::ControllerFile Designed(double p = 0.5,
                            crone::ResetStrategy strategy = crone::ResetStrategy::kLag) {
  io::DesignConfig config =
      io::LoadDesignConfig(CREST_SOURCE_DIR "/deploy/designs/paper_table1.yaml");
  config.reset.p = p;
  config.reset.strategy = strategy;
  crone::CertifyOptions options;
  options.frequency_domain = false;
  return DesignController(config, options).file;
}

TEST(VerifyCertificate, AnUntouchedFileVerifiesForEveryStrategy) {
  int verified = 0;
  for (const auto strategy : {crone::ResetStrategy::kLag, crone::ResetStrategy::kFirstOrderFilter,
                              crone::ResetStrategy::kIntegrator}) {
    const io::ControllerFile file = Designed(0.5, strategy);
    if (!io::IsCertified(file)) continue;  // nothing claimed, nothing to verify
    const CertificateCheck check = VerifyCertificate(file);
    EXPECT_TRUE(check.verified) << crone::ToString(strategy) << ": " << check.refusal;
    ASSERT_TRUE(check.certificate.has_value());
    EXPECT_TRUE(check.certificate->certified());
    EXPECT_GT(check.seconds, 0.0);
    verified += check.verified ? 1 : 0;
    std::cout << crone::ToString(strategy) << ": verified in " << check.seconds * 1e3 << " ms\n";
  }
  EXPECT_GE(verified, 2);  // the paper's lag and first-order filter designs at p = 0.5 at least
  // Through the JSON and back: 17 digits give the identical doubles, so the check is exact.
  const io::ControllerFile file = Designed();
  ASSERT_TRUE(io::IsCertified(file));
  EXPECT_TRUE(VerifyCertificate(io::ControllerFromJson(io::ControllerToJson(file), "x")).verified);
}

TEST(VerifyCertificate, AnExactDelayCertificateIsSolvedAgainInTheFrequencyDomain) {
  io::DesignConfig config =
      io::LoadDesignConfig(CREST_SOURCE_DIR "/deploy/designs/paper_table1.yaml");
  config.stability_delay = crone::DelayTreatment::Exact();
  config.reset.p = 0.75;
  const io::ControllerFile file = DesignController(config).file;
  ASSERT_TRUE(io::IsCertified(file));
  EXPECT_EQ(file.certificate["method"], "frequency-domain H_beta");
  EXPECT_EQ(file.certificate["delay"], "exact");
  const CertificateCheck check =
      VerifyCertificate(io::ControllerFromJson(io::ControllerToJson(file), "x"));
  EXPECT_TRUE(check.verified) << check.refusal;
  ASSERT_TRUE(check.certificate.has_value());
  EXPECT_EQ(check.certificate->method, "frequency-domain H_beta");
  // Table I's own p = 0.5 is not certified with the delay: the file says so and claims nothing.
  config.reset.p = 0.5;
  EXPECT_FALSE(io::IsCertified(DesignController(config).file));
}

TEST(VerifyCertificate, AFlippedGainWithTheCertificateCopiedIsRefusedNamingTheGain) {
  io::ControllerFile file = Designed();
  const double gain = file.controller.nonreset.gain;
  file.controller.nonreset.gain = -gain;
  const CertificateCheck check = VerifyCertificate(file);
  EXPECT_FALSE(check.verified);
  EXPECT_NE(check.refusal.find("nonreset.gain is -"), std::string::npos) << check.refusal;
  EXPECT_NE(check.refusal.find("not the ones the certificate was made for"), std::string::npos)
      << check.refusal;
}

TEST(VerifyCertificate, AnEditedSectionOrResetMatrixIsRefusedNamingTheCoefficient) {
  io::ControllerFile section = Designed();
  section.controller.nonreset.sections.at(2).a1 *= 1.0 + 1e-6;
  EXPECT_NE(VerifyCertificate(section).refusal.find("nonreset section 2 a1 is"), std::string::npos)
      << VerifyCertificate(section).refusal;
  io::ControllerFile reset = Designed();
  reset.controller.reset.Ad(0, 0) *= 1.001;
  EXPECT_NE(VerifyCertificate(reset).refusal.find("reset.Ad(0, 0) is"), std::string::npos)
      << VerifyCertificate(reset).refusal;
  io::ControllerFile fractions = Designed();
  fractions.controller.p = 0.25;  // the label, not the matrices
  EXPECT_NE(VerifyCertificate(fractions).refusal.find("with gamma 0.5 and p 0.25 gives"),
            std::string::npos)
      << VerifyCertificate(fractions).refusal;
}

TEST(VerifyCertificate, ACertificateCopiedOntoALoopItDoesNotCoverIsRefused) {
  // The paper's full reset (p = 0) is not certifiable; labelled certified, it is solved again.
  io::ControllerFile full = Designed(0.0);
  ASSERT_FALSE(io::IsCertified(full));
  full.certificate = {{"certified", true}};
  const CertificateCheck check = VerifyCertificate(full);
  EXPECT_FALSE(check.verified);
  EXPECT_NE(check.refusal.find("solved again on the loaded controller and its plant, it does not "
                               "hold"),
            std::string::npos)
      << check.refusal;
  // The sections and the basis flipped together still match each other: the loop they make is
  // unstable, and the certificate solved again says so.
  io::ControllerFile both = Designed();
  both.controller.nonreset.gain = -both.controller.nonreset.gain;
  const crone::Zpk& n = both.basis->nonreset;
  both.basis->nonreset = crone::Zpk(-n.gain(), n.zeros(), n.poles(), n.delay_s());
  EXPECT_NE(VerifyCertificate(both).refusal.find("does not hold"), std::string::npos)
      << VerifyCertificate(both).refusal;
}

TEST(VerifyCertificate, NoClaimOrNoBasisIsNeverVerified) {
  io::ControllerFile none = Designed();
  none.certificate = nullptr;
  EXPECT_EQ(VerifyCertificate(none).refusal, "it does not claim a certificate");
  io::ControllerFile no_basis = Designed();
  no_basis.basis.reset();
  EXPECT_EQ(VerifyCertificate(no_basis).refusal,
            "it claims a certificate but has no certification_basis to check it against");
}

// Table I's design at p = 0.75 on a synthetic measurement of its plant (1 Hz to 2 kHz, the 250 us
// delay in the data), certified with the delay exactly, with latency budget D.
io::ControllerFile DesignedOnData(int budget = 0) {
  const std::string file = testing::TempDir() + "crest_verify_" + std::to_string(getpid()) + ".csv";
  const crone::Zpk plant = crone::Zpk::FromPolynomials({0.5474}, {0.5718, 0.95, 146.3}, 2.5e-4);
  test::WriteMeasurement(plant, file, 1.0, 2000.0);
  std::string yaml = test::paper::kTableIDesignYaml;
  yaml.replace(yaml.find("stability: { delay: ignore }"), 28, "stability: { delay: exact }");
  yaml.replace(yaml.find("p: 0.5"), 6, "p: 0.75");
  io::DesignConfig config = io::ParseDesignConfig(
      "plant: { frequency_data: " + file + ", delay_s: 2.5e-4 }\n" + yaml, "data.yaml");
  config.latency_budget_samples = budget;
  io::ControllerFile designed = DesignController(config).file;
  std::filesystem::remove(file);
  return designed;
}

TEST(VerifyCertificate, ACertificateOnAMeasurementCarriesItAndIsSolvedAgainOnIt) {
  const io::ControllerFile file = DesignedOnData();
  ASSERT_TRUE(io::IsCertified(file)) << file.certificate.dump(2);
  ASSERT_TRUE(file.basis && file.basis->plant.data());
  EXPECT_EQ(file.basis->measured_in.rfind(testing::TempDir(), 0), 0u) << file.basis->measured_in;
  // Through the JSON (the measurement written into the file) and back: verified, and the beta
  // solved again (the middle of the feasible interval) is the design's to 1e-9.
  const nlohmann::json j = io::ControllerToJson(file);
  ASSERT_TRUE(j["certification_basis"].contains("measured_plant"));
  EXPECT_EQ(j["certification_basis"]["measured_plant"]["omega_rad_s"].size(), 400u);
  EXPECT_FALSE(j["certification_basis"].contains("plant"));
  const io::ControllerFile back = io::ControllerFromJson(j, "x");
  const CertificateCheck check = VerifyCertificate(back);
  ASSERT_TRUE(check.verified) << check.refusal;
  ASSERT_EQ(check.certificate->beta.size(), 1);
  const double beta = file.certificate["beta"][0].get<double>();
  EXPECT_NEAR(check.certificate->beta(0), beta, 1e-9 * std::abs(beta));
  // The measurement read back is the one written: every point to 1e-15.
  const crone::FrequencyData &m0 = *file.basis->plant.data(), &m1 = *back.basis->plant.data();
  for (size_t i = 0; i < m0.values().size(); ++i)
    ASSERT_LT(std::abs(m1.values()[i] - m0.values()[i]), 1e-15 * std::abs(m0.values()[i])) << i;

  // Edited after the design, the reset fraction is refused; a measurement whose loop the
  // certificate does not cover (3 times the plant) is solved again and refused.
  io::ControllerFile edited = back;
  edited.controller.p = 0.5;
  EXPECT_NE(VerifyCertificate(edited).refusal.find("its base with gamma 0.5 and p 0.5 gives"),
            std::string::npos)
      << VerifyCertificate(edited).refusal;
  nlohmann::json louder = j;
  for (auto& v : louder["certification_basis"]["measured_plant"]["magnitude"])
    v = v.get<double>() * 3.0;
  const CertificateCheck refused = VerifyCertificate(io::ControllerFromJson(louder, "x"));
  EXPECT_NE(refused.refusal.find("does not hold"), std::string::npos) << refused.refusal;
}

TEST(VerifyCertificate, AMeasuredBasisCarriesTheLatencyBudgetsDelay) {
  // D = 2 at 20 kHz: the measurement in the basis is the measured one delayed by 100 us, and its
  // delay the plant's plus the budget's.
  const io::ControllerFile none = DesignedOnData(0), two = DesignedOnData(2);
  ASSERT_TRUE(none.basis && two.basis);
  EXPECT_NEAR(two.basis->plant.delay_s(), 3.5e-4, 1e-15);
  const crone::FrequencyData &a = *none.basis->plant.data(), &b = *two.basis->plant.data();
  for (size_t i = 0; i < a.values().size(); i += 40) {
    const double w = a.omega_rad_s()[i];
    EXPECT_LT(std::abs(b.values()[i] - a.values()[i] * std::polar(1.0, -w * 1e-4)),
              1e-12 * std::abs(a.values()[i]))
        << w;
    // The unwrapped phase too (the whole turns resolved as in the measurement).
    EXPECT_NEAR(b.PhaseRad(w), a.PhaseRad(w) - w * 1e-4, 1e-12) << w;
  }
}

}  // namespace
}  // namespace crest::design
