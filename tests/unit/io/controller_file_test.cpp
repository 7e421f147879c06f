#include "io/controller_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "common/errors.hpp"
#include "io/json_util.hpp"

namespace crest::io {
namespace {

ControllerFile TableIController(crone::ResetStrategy strategy = crone::ResetStrategy::kLag) {
  const crone::Plant plant =
      crone::Plant::FromModel(crone::Zpk::FromPolynomials({0.5474}, {0.5718, 0.95, 146.3}, 2.5e-4));
  const auto d = crone::DesignCroneReset(plant, crone::Crone1Spec{}, {strategy, 0.5, 0.5});
  return {crone::Discretize(d, 20000.0), {{"nu", d.nu}}, nullptr, std::nullopt};
}

// What reading doc as c.json refuses it with ("no error" when it is read).
std::string ErrorOf(const nlohmann::json& doc) {
  try {
    ControllerFromJson(doc, "c.json");
  } catch (const InvalidSpec& e) {
    return e.what();
  }
  return "no error";
}

TEST(ControllerFile, RoundTripIsBitIdentical) {
  for (auto strategy : {crone::ResetStrategy::kLag, crone::ResetStrategy::kNone,
                        crone::ResetStrategy::kIntegrator}) {
    const ControllerFile original = TableIController(strategy);
    const std::filesystem::path path =
        std::filesystem::temp_directory_path() /
        ("crest-controller-test-" + std::to_string(::getpid()) + ".json");
    SaveControllerFile(path, original);
    const ControllerFile loaded = LoadControllerFile(path);
    std::filesystem::remove(path);
    const auto& a = original.controller;
    const auto& b = loaded.controller;
    EXPECT_EQ(a.nonreset.gain, b.nonreset.gain);
    ASSERT_EQ(a.nonreset.sections.size(), b.nonreset.sections.size());
    for (size_t i = 0; i < a.nonreset.sections.size(); ++i) {
      EXPECT_EQ(a.nonreset.sections[i].b0, b.nonreset.sections[i].b0);
      EXPECT_EQ(a.nonreset.sections[i].b1, b.nonreset.sections[i].b1);
      EXPECT_EQ(a.nonreset.sections[i].a2, b.nonreset.sections[i].a2);
    }
    EXPECT_EQ(a.reset.Ad, b.reset.Ad);
    EXPECT_EQ(a.reset.Bd, b.reset.Bd);
    EXPECT_EQ(a.reset.C, b.reset.C);
    EXPECT_EQ(a.reset.reset_matrix, b.reset.reset_matrix);
    EXPECT_EQ(a.reset_base.A, b.reset_base.A);
    EXPECT_EQ(a.strategy, b.strategy);
    // Same numbers, same outputs.
    crone::DiscreteResetController ra(a), rb(b);
    for (int k = 0; k < 2000; ++k) {
      const double e = std::sin(0.013 * k);
      ASSERT_EQ(ra.Step(e), rb.Step(e)) << k;
    }
  }
}

TEST(ControllerFile, TheLatencyBudgetItWasDesignedForTravelsWithIt) {
  ControllerFile file = TableIController();
  file.latency_budget_samples = 3;
  const nlohmann::json j = ControllerToJson(file);
  EXPECT_EQ(j["designed_for"]["latency_budget_samples"], 3);
  EXPECT_TRUE(j["designed_for"]["total_delay_s"].is_null());  // no basis: no plant to say it
  EXPECT_EQ(ControllerFromJson(j, "c.json").latency_budget_samples, 3);
  nlohmann::json old = j;
  old.erase("designed_for");  // a file from before: designed for D = 0
  EXPECT_EQ(ControllerFromJson(old, "c.json").latency_budget_samples, 0);
  for (const nlohmann::json& bad :
       {nlohmann::json(-1), nlohmann::json(257), nlohmann::json(2.5), nlohmann::json("2")}) {
    nlohmann::json b = j;
    b["designed_for"]["latency_budget_samples"] = bad;
    try {
      ControllerFromJson(b, "c.json");
      FAIL() << bad.dump() << " accepted";
    } catch (const InvalidSpec& e) {
      EXPECT_NE(std::string(e.what()).find("c.json: designed_for.latency_budget_samples " +
                                           bad.dump() + " must be an integer in 0..256"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(ControllerFile, MalformedFilesAreRefusedWithTheirKey) {
  nlohmann::json j = ControllerToJson(TableIController());
  nlohmann::json bad = j;
  bad["reset"]["gamma"] = 2.0;
  EXPECT_EQ(ErrorOf(bad), "c.json: reset.gamma = 2 outside [0, 1]");
  bad = j;
  bad["reset"]["Ad"] = {{1.0, 0.0}};
  EXPECT_NE(ErrorOf(bad).find("reset (Ad, Bd, C, D): A is 1x2, not square"), std::string::npos)
      << ErrorOf(bad);
  bad = j;
  bad["sample_rate_hz"] = "fast";
  EXPECT_EQ(ErrorOf(bad), "c.json: sample_rate_hz = \"fast\" is not a finite number");
  bad = j;
  bad["format"] = "something";
  EXPECT_NE(ErrorOf(bad).find("not a crest controller file"), std::string::npos);
  bad = j;
  bad["nonreset"]["sections"][0]["a"] = {2.0, 0.1, 0.2};
  EXPECT_NE(ErrorOf(bad).find("nonreset.sections[0] must have"), std::string::npos) << ErrorOf(bad);
  bad = j;
  bad["reset"].erase("base");
  EXPECT_EQ(ErrorOf(bad), "c.json: missing key reset.base");
}

TEST(ControllerFile, AMeasuredBasisIsReadBackAndItsFaultsAreNamed) {
  // A measured plant: a mass line with a 250 us delay at 50 points from 1 Hz to 2 kHz.
  std::vector<double> w;
  std::vector<crone::Complex> values;
  for (int i = 0; i < 50; ++i) {
    w.push_back(crone::HzToRadS(std::pow(2000.0, i / 49.0)));
    values.push_back(std::polar(1.0 / (w.back() * w.back()), crone::kPi - w.back() * 2.5e-4));
  }
  ControllerFile file = TableIController();
  file.basis = CertificationBasis{crone::Zpk(2.0, {}, {{-5.0, 0.0}}),
                                  crone::Plant::FromData(crone::FrequencyData(w, values), 2.5e-4),
                                  crone::DelayTreatment::Exact(), "stage.csv"};
  const nlohmann::json j = ControllerToJson(file);
  EXPECT_EQ(j["designed_for"]["total_delay_s"], 2.5e-4);
  const ControllerFile back = ControllerFromJson(j, "c.json");
  ASSERT_TRUE(back.basis && back.basis->plant.data());
  EXPECT_EQ(back.basis->measured_in, "stage.csv");
  EXPECT_EQ(back.basis->plant.delay_s(), 2.5e-4);
  // The mass line's phase is -180 deg less the delay, read back with the same whole turns.
  for (size_t i = 0; i < w.size(); i += 7)
    EXPECT_NEAR(back.basis->plant.data()->PhaseRad(w[i]), -crone::kPi - w[i] * 2.5e-4, 1e-12);

  const std::string where = "c.json: certification_basis.measured_plant";
  nlohmann::json bad = j;
  bad["certification_basis"]["measured_plant"]["magnitude"][3] = nullptr;  // NaN as JSON writes it
  EXPECT_EQ(ErrorOf(bad), where + ".magnitude[3] = null is not a finite number");
  bad = j;
  bad["certification_basis"]["measured_plant"]["magnitude"][4] = -1.0;
  EXPECT_EQ(ErrorOf(bad), where + ".magnitude[4] = -1 must be positive");
  bad = j;
  bad["certification_basis"]["measured_plant"]["phase_rad"].erase(0);
  EXPECT_EQ(ErrorOf(bad),
            where +
                ": omega_rad_s, magnitude and phase_rad have 50, 50 and 49 entries; one "
                "of each per frequency");
  bad = j;
  std::swap(bad["certification_basis"]["measured_plant"]["omega_rad_s"][5],
            bad["certification_basis"]["measured_plant"]["omega_rad_s"][6]);
  EXPECT_NE(ErrorOf(bad).find(where + ": frequency data point 6: frequency"), std::string::npos)
      << ErrorOf(bad);
  bad = j;
  bad["certification_basis"]["measured_plant"]["delay_s"] = -1e-4;
  EXPECT_EQ(ErrorOf(bad), where + ".delay_s = -0.0001 must be >= 0");
  bad = j;
  bad["certification_basis"]["delay"] = "ignore";
  EXPECT_EQ(ErrorOf(bad),
            "c.json: certification_basis.delay = ignore: a measured plant is certified with its "
            "delay as measured (exact)");
  bad = j;
  bad["certification_basis"]["plant"] = ZpkToJson(crone::Zpk(1.0, {}, {{-1.0, 0.0}}));
  EXPECT_EQ(ErrorOf(bad),
            "c.json: certification_basis needs plant (a model) or measured_plant, one of them");
}

}  // namespace
}  // namespace crest::io
