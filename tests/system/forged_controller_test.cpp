// Controller files edited as an adversary would, launched: the certificate is checked against the
// coefficients the file carries before any process starts, and a file whose certificate does not
// verify is refused with exit code 3 (not certified), naming what differs; the untouched file runs.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

using crest::test::Crest;
using crest::test::kDeploy;
using crest::test::Text;
using crest::test::Variant;

// crest design of the paper's controller (p and the sample rate as given) into dir/design; its
// controller file.
nlohmann::json Designed(const std::string& dir, const std::string& p = "0.5",
                        const std::string& rate = "20000") {
  std::string design = Text(kDeploy + "/designs/paper_table1.yaml");
  design.replace(design.find("p: 0.5"), 6, "p: " + p);
  design.replace(design.find("sample_rate_hz: 20000"), 21, "sample_rate_hz: " + rate);
  std::ofstream(dir + "/design.yaml") << design;
  const auto r = Crest("design " + dir + "/design.yaml --out " + dir + "/design");
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.out;  // 3: designed, not certified
  return nlohmann::json::parse(Text(dir + "/design/controller.json"));
}

// local.yaml with its controller loaded from `controller`, launched in lockstep for 0.1 s.
crest::test::CommandResult LaunchWith(const std::string& dir, const nlohmann::json& controller) {
  std::ofstream(dir + "/controller.json") << controller.dump(2);
  std::ofstream(dir + "/reset_controller.yaml")
      << "controller: { file: " << dir << "/controller.json }\n";
  const std::string deploy = Variant("local.yaml", dir + "/local.yaml",
                                     {{"reset_controller: params/reset_controller.yaml",
                                       "reset_controller: " + dir + "/reset_controller.yaml"}});
  return Crest("launch " + deploy + " --domain 160 --duration-s 0.1 --run-dir " + dir);
}

void ExpectRefused(const crest::test::CommandResult& r, const std::string& what) {
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("its certificate does not verify: " + what), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("nothing was started"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("configured"), std::string::npos) << "a process started:\n" << r.out;
}

TEST(ForgedController, TheUntouchedFileVerifiesAndRuns) {
  const std::string dir = crest::test::TempDir("forged_none");
  const auto r = LaunchWith(dir, Designed(dir));
  EXPECT_EQ(r.exit_code, 0) << r.out;
}

TEST(ForgedController, AFlippedGainSignWithTheCertificateCopiedIsRefused) {
  const std::string dir = crest::test::TempDir("forged_gain");
  nlohmann::json c = Designed(dir);
  const double gain = c["nonreset"]["gain"].get<double>();
  c["nonreset"]["gain"] = -gain;
  ExpectRefused(LaunchWith(dir, c), "nonreset.gain is -");
}

TEST(ForgedController, AControllerForAnotherSampleRateIsRefusedNamingBoth) {
  const std::string dir = crest::test::TempDir("forged_rate");
  const auto r = LaunchWith(dir, Designed(dir, "0.5", "10000"));
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("controller.json was discretised at 10000 Hz, the deployment runs at 20000 "
                       "Hz: its certificate does not cover this loop"),
            std::string::npos)
      << r.out;
}

TEST(ForgedController, AControllerCertifiedOnAnotherPlantIsRefusedAStudyConditionIsNot) {
  const std::string dir = crest::test::TempDir("forged_plant");
  // The paper's stage with twice its mass (the same delay): the start-up design's certificate was
  // solved on the paper's plant.
  std::ofstream(dir + "/heavy.yaml")
      << "plant: { numerator: [0.5474], denominator: [1.1436, 0.95, 146.3], delay_s: 2.5e-4 }\n";
  const std::string heavy = Variant(
      "local.yaml", dir + "/heavy_stage.yaml",
      {{"plant_emulator: params/plant_emulator.yaml", "plant_emulator: " + dir + "/heavy.yaml"}});
  const auto r = Crest("launch " + heavy + " --domain 160 --duration-s 0.1 --run-dir " + dir);
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("was certified on another plant than the emulator's model (" + dir +
                       "/heavy.yaml): at 1 Hz its plant gives |P| "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("its certificate does not cover this loop"), std::string::npos) << r.out;
  // The study's 1 % heavier stage is a declared condition on the paper's model: it runs.
  const std::string study =
      Variant("local.yaml", dir + "/study.yaml",
              {{"plant_emulator: params/plant_emulator.yaml",
                "plant_emulator: params/studies/plant_emulator_disturbed.yaml"}});
  const auto s =
      Crest("launch " + study + " --domain 160 --duration-s 0.1 --run-dir " + dir + "/study");
  EXPECT_EQ(s.exit_code, 0) << s.out;
}

TEST(ForgedController, AFullResetControllerLabelledCertifiedIsRefused) {
  const std::string dir = crest::test::TempDir("forged_label");
  nlohmann::json c = Designed(dir, "0");
  ASSERT_FALSE(c["certificate"]["certified"].get<bool>());
  c["certificate"] = {{"certified", true}};
  ExpectRefused(LaunchWith(dir, c),
                "solved again on the loaded controller and its plant, it does not hold");
  // --allow-uncertified still runs it, and says so in the summary.
  std::ofstream(dir + "/controller.json") << c.dump(2);
  const auto allowed = Crest("launch " + dir + "/local.yaml --domain 160 --duration-s 0.1 " +
                             "--allow-uncertified --force --run-dir " + dir);
  EXPECT_EQ(allowed.exit_code, 1) << allowed.out;  // it ran; the summary fails it
  EXPECT_NE(allowed.out.find("the controller ran uncertified (--allow-uncertified)"),
            std::string::npos)
      << allowed.out;
}

}  // namespace
