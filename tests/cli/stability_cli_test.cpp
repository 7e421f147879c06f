// crest stability end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "support/run_command.hpp"

namespace {

using crest::test::Crest;
namespace fs = std::filesystem;

const std::string kPaper = std::string(CREST_SOURCE_DIR) + "/deploy/designs/paper_table1.yaml";

std::string Variant(const std::string& dir, const std::string& name, const std::string& from,
                    const std::string& to) {
  std::ifstream in(kPaper);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(CrestStability, TableIJsonHasEveryField) {
  const auto r = Crest("stability " + kPaper + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key :
       {"certified", "method", "beta", "p_rho", "p_eigenvalues", "margin", "base_linear_stable",
        "verification", "frequency_domain", "reason", "delay"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j["certified"].get<bool>());
  EXPECT_EQ(j["method"], "H_beta LMI (CSDP)");
  EXPECT_EQ(j["delay"], "ignore");
  EXPECT_TRUE(j["reason"].is_null());
  EXPECT_EQ(j["p_eigenvalues"].size(), 10u);
  for (const auto& e : j["p_eigenvalues"]) EXPECT_GT(e.get<double>(), 0.0);
  for (const char* key :
       {"min_p_eigenvalue", "max_lyapunov_eigenvalue", "equality_residual", "resets"})
    EXPECT_TRUE(j["verification"].contains(key)) << key;
  EXPECT_TRUE(j["verification"]["passed"].get<bool>());
  ASSERT_EQ(j["frequency_domain"]["beta_interval"].size(), 2u);
  EXPECT_TRUE(j["methods_agree"].get<bool>());
}

// The terminal shows four significant digits (--json keeps every one).
TEST(CrestStability, HumanOutputHasDigitsForReading) {
  const auto r = Crest("stability " + kPaper);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("margin t*           1.483e-05\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("beta, P_rho         [-0.7509], [[172.3]]"), std::string::npos) << r.out;
  EXPECT_FALSE(std::regex_search(r.out, std::regex("[0-9]{9}"))) << "no long digit strings:\n"
                                                                 << r.out;
  const auto j = nlohmann::json::parse(Crest("stability " + kPaper + " --json").out);
  EXPECT_NE(j["margin"].dump().size(), std::string("1.483e-05").size()) << "JSON keeps them";
}

TEST(CrestStability, NotCertifiedExitsThreeWithAReason) {
  const std::string dir = crest::test::TempDir("stability");
  const auto gain = Crest("stability " +
                          Variant(dir, "gain.yaml", "c0_gain: describing_function",
                                  "c0_gain: describing_function\n  gain_factor: 30") +
                          " --json");
  EXPECT_EQ(gain.exit_code, 3) << gain.out;
  const auto j = nlohmann::json::parse(gain.out);
  EXPECT_FALSE(j["certified"].get<bool>());
  EXPECT_FALSE(j["base_linear_stable"].get<bool>());
  EXPECT_NE(j["reason"].get<std::string>().find("base linear loop is unstable"), std::string::npos);
  const auto full = Crest("stability " + Variant(dir, "full.yaml", "p: 0.5 }", "p: 0 }"));
  EXPECT_EQ(full.exit_code, 3);
  EXPECT_NE(full.out.find("not proven"), std::string::npos) << full.out;
  fs::remove_all(dir);
}

TEST(CrestStability, DelayChoiceIsReported) {
  const auto r = Crest("stability " + kPaper + " --json --delay pade:1");
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["delay"], "pade:1");
  EXPECT_EQ(j["states"], 11);
  EXPECT_EQ(Crest("stability " + kPaper + " --delay exactly").exit_code, 2);
}

TEST(CrestStability, TheExactDelayRefusesTableIAndSaysWhereTheBoundsCross) {
  const auto r = Crest("stability " + kPaper + " --json --delay exact");
  EXPECT_EQ(r.exit_code, 3) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["delay"], "exact");
  EXPECT_EQ(j["method"], "frequency-domain H_beta");
  EXPECT_EQ(j["status"], "infeasible");
  EXPECT_TRUE(j["base_linear_stable"].get<bool>());
  EXPECT_EQ(j["frequency_domain"]["nyquist_unstable_poles"], 0);
  EXPECT_NEAR(j["frequency_domain"]["upper_binding_hz"].get<double>(), 622.1, 1.0);
  const auto text = Crest("stability " + kPaper + " --delay exact");
  EXPECT_NE(text.out.find("bound from above by 622."), std::string::npos) << text.out;
  const auto range = Crest("stability " + kPaper + " --delay exact --range --json");
  EXPECT_EQ(range.exit_code, 0) << range.out;
  const auto edges = nlohmann::json::parse(range.out)["edges"];
  ASSERT_EQ(edges.size(), 10u);
  EXPECT_NEAR(edges[5]["p_min"].get<double>(), 0.631, 0.0035);
}

TEST(CrestStability, MalformedPlantsAreClearErrors) {
  const std::string dir = crest::test::TempDir("stability-bad");
  const auto no_states =
      Crest("stability " +
            Variant(dir, "static.yaml", "denominator: [0.5718, 0.95, 146.3]", "denominator: [2]"));
  EXPECT_EQ(no_states.exit_code, 2) << no_states.out;
  EXPECT_NE(no_states.out.find("static.yaml:4: plant has no states"), std::string::npos)
      << no_states.out;
  const auto nan =
      Crest("stability " + Variant(dir, "nan.yaml", "numerator: [0.5474]", "numerator: [.nan]"));
  EXPECT_EQ(nan.exit_code, 2);
  EXPECT_NE(nan.out.find("not a finite number"), std::string::npos) << nan.out;
  const auto key = Crest("stability " + Variant(dir, "key.yaml", "stability: { delay: ignore }",
                                                "stability: { delay: pade:x }"));
  EXPECT_EQ(key.exit_code, 2);
  EXPECT_NE(key.out.find("stability.delay = pade:x"), std::string::npos) << key.out;
  fs::remove_all(dir);
}

}  // namespace

namespace {

// The paper's plant with its delay, "measured" from 1 Hz to 2 kHz: the columns crest identify and
// crest design share.
std::string MeasuredPlant(const std::string& dir) {
  const std::string path = dir + "/plant.csv";
  std::ofstream out(path);
  out.precision(17);
  out << "hz,magnitude_db,phase_deg,coherence\n";
  for (int i = 0; i < 400; ++i) {
    const double hz = std::pow(2000.0, i / 399.0), w = 2.0 * M_PI * hz;
    const std::complex<double> s(0.0, w);
    const std::complex<double> p =
        0.5474 / (0.5718 * s * s + 0.95 * s + 146.3) * std::exp(-s * 2.5e-4);
    out << hz << "," << 20.0 * std::log10(std::abs(p)) << "," << std::arg(p) * 180.0 / M_PI
        << ",1\n";
  }
  return path;
}

TEST(CrestStability, AMeasuredPlantIsCertifiedOnItsDataWithTheDelayAsMeasured) {
  const std::string dir = crest::test::TempDir("stability-data");
  const std::string data = MeasuredPlant(dir);
  const std::string config =
      Variant(dir, "data.yaml",
              "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.5e-4 }",
              "plant: { frequency_data: " + data + ", delay_s: 2.5e-4, integrators: 0 }");
  // Table I's p = 0.5 is not certified with the delay; p = 0.75 is, on the data as on the model.
  std::ifstream in(config);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("p: 0.5"), 6, "p: 0.75");
  text.replace(text.find("stability: { delay: ignore }"), 28, "");
  std::ofstream(config) << text;
  const auto r = Crest("stability " + config + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["method"], "frequency-domain H_beta");
  EXPECT_EQ(j["scope"]["plant"], "measured: " + data + ", 1 to 2000 Hz");
  EXPECT_EQ(j["scope"]["delay"], "exact");
  EXPECT_NEAR(j["frequency_domain"]["beta_interval"][0].get<double>(), -0.0317383, 1e-5);
  EXPECT_NEAR(j["frequency_domain"]["beta_interval"][1].get<double>(), 0.00743162, 1e-5);
  // The LMI has no model to work on: ignore is refused, naming the key.
  std::ofstream(dir + "/ignore.yaml") << text << "stability: { delay: ignore }\n";
  const auto ignore = Crest("stability " + dir + "/ignore.yaml");
  EXPECT_EQ(ignore.exit_code, 2) << ignore.out;
  EXPECT_NE(ignore.out.find("stability.delay = ignore: a measured plant is certified with its "
                            "delay as measured"),
            std::string::npos)
      << ignore.out;
  fs::remove_all(dir);
}

}  // namespace
