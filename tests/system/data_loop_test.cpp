// The data loop, closed on data alone (issue 15, item 5): identify the emulated stage under a
// stabilising linear controller, design a reset controller from the measured plant P = T/(C S),
// certify it with the frequency-domain H_beta test on the same data with the delay as measured,
// compare with the design and certificate made from the stage's model, then deploy and run it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

using crest::test::Crest;
using crest::test::kDeploy;
using crest::test::Text;

// Table I's design config with its plant line, p and stability line replaced.
std::string Config(const std::string& path, const std::string& plant, const std::string& p) {
  std::string text = Text(kDeploy + "/designs/paper_table1.yaml");
  const std::string paper_plant =
      "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.5e-4 }";
  text.replace(text.find(paper_plant), paper_plant.size(), plant);
  text.replace(text.find("p: 0.5"), 6, "p: " + p);
  text.replace(text.find("stability: { delay: ignore }"), 28, "");  // the default: exact
  std::ofstream(path) << text;
  return path;
}

nlohmann::json Json(const crest::test::CommandResult& r) {
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.out;
  return nlohmann::json::parse(r.out.substr(r.out.find('{')));
}

TEST(DataLoop, IdentifyDesignAndCertifyFromTheMeasuredPlantMatchTheModel) {
  const std::string dir = crest::test::TempDir("data_loop");
  // 1. Identify under the linear CRONE controller (p = 1): S, T and the plant P = T/(C S). The
  //    plant the controller sees is the stage's with its 250 us delay and the zero-order hold's
  //    half sample (25 us at 20 kHz).
  const std::string model_plant =
      "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.75e-4 }";
  const std::string linear = Config(
      dir + "/linear.yaml",
      "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.5e-4 }", "1.0");
  const auto id = Crest("identify " + linear +
                        " --f-min-hz 5 --f-max-hz 2000 --points 40 --amplitude-m 2e-6 --out " +
                        dir + "/id --json");
  ASSERT_EQ(id.exit_code, 0) << id.out;
  ASSERT_TRUE(std::filesystem::exists(dir + "/id/plant.csv"));
  // The two top lines move the stage by less than 2 encoder counts (10 nm): their plant would be
  // quantisation, so they are left out and named with the reason (crone::AssessLine).
  EXPECT_EQ(crest::test::Csv(dir + "/id/plant.csv").size(), 38u);
  {
    std::ifstream in(dir + "/id/identification.json");
    const auto summary = nlohmann::json::parse(in);
    ASSERT_EQ(summary["dropped_lines"].size(), 2u) << summary["dropped_lines"];
    EXPECT_NEAR(summary["dropped_lines"][0]["frequency_hz"].get<double>(), 1666.67, 0.01);
    EXPECT_NEAR(summary["dropped_lines"][1]["frequency_hz"].get<double>(), 2000.0, 1e-9);
    for (const auto& d : summary["dropped_lines"])
      EXPECT_NE(d["reason"].get<std::string>().find("encoder counts (at least 3)"),
                std::string::npos)
          << d;
  }

  // 2. Design Table I's reset controller (p = 0.75) from the data and from the model.
  const std::string data = Config(
      dir + "/data.yaml",
      "plant: { frequency_data: " + dir + "/id/plant.csv, delay_s: 2.75e-4, integrators: 0 }",
      "0.75");
  const std::string model = Config(dir + "/model.yaml", model_plant, "0.75");
  const nlohmann::json d = Json(Crest("design " + data + " --json"));
  const nlohmann::json m = Json(Crest("design " + model + " --json"));
  EXPECT_NEAR(d["nu"].get<double>() / m["nu"].get<double>(), 1.0, 0.005);
  EXPECT_NEAR(d["c0"].get<double>() / m["c0"].get<double>(), 1.0, 0.005);
  // The continuous margins: the model's 275 us stands for the delay and the hold's half sample.
  EXPECT_NEAR(d["open_loop_continuous"]["crossover_hz"].get<double>(),
              m["open_loop_continuous"]["crossover_hz"].get<double>(), 0.5);
  EXPECT_NEAR(d["open_loop_continuous"]["phase_margin_deg"].get<double>(),
              m["open_loop_continuous"]["phase_margin_deg"].get<double>(), 0.5);
  // As run, the data hold the hold already and the true model (250 us) gets it by its exact
  // zero-order-hold discretisation: the same loop.
  const nlohmann::json m250 = Json(Crest(
      "design " +
      Config(dir + "/model250.yaml",
             "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.5e-4 }",
             "0.75") +
      " --json"));
  EXPECT_NEAR(d["open_loop"]["crossover_hz"].get<double>(),
              m250["open_loop"]["crossover_hz"].get<double>(), 0.5);
  EXPECT_NEAR(d["open_loop"]["phase_margin_deg"].get<double>(),
              m250["open_loop"]["phase_margin_deg"].get<double>(), 0.5);
  EXPECT_TRUE(d["analysis_band_hz"]["within_measured_data"].get<bool>());

  // 3. Certify on the same data, the delay as measured: the model's verdict and interval.
  const nlohmann::json cd = Json(Crest("stability " + data + " --json"));
  const nlohmann::json cm = Json(Crest("stability " + model + " --json"));
  ASSERT_TRUE(cm["certified"].get<bool>()) << cm.dump(2);
  ASSERT_TRUE(cd["certified"].get<bool>()) << cd.dump(2);
  EXPECT_EQ(cd["method"], "frequency-domain H_beta");
  EXPECT_EQ(cd["scope"]["plant"].get<std::string>().rfind("measured: ", 0), 0u);
  const auto& fi = cd["frequency_domain"]["beta_interval"];
  const auto& mi = cm["frequency_domain"]["beta_interval"];
  const double width = mi[1].get<double>() - mi[0].get<double>();
  EXPECT_NEAR(fi[0].get<double>(), mi[0].get<double>(), 0.05 * width);
  EXPECT_NEAR(fi[1].get<double>(), mi[1].get<double>(), 0.05 * width);

  // 4. Deploy and run it, designed at start-up from the data: the controller file carries the
  //    measurement as its certification basis, its loader solves the certificate again on it, and
  //    the deploy gate finds the measurement to be of the emulated stage. Beside it, the model
  //    design on the same deployment.
  auto deploy_with = [&](const std::string& name, const std::string& design,
                         const std::string& stage) {
    std::ofstream(dir + "/" + name + "_controller.yaml")
        << "controller: { design: " << design << " }\n"
        << "reference: { kind: sine, amplitude_m: 1.0e-6, frequency_hz: 10, duration_s: 0.2 }\n";
    std::vector<std::pair<std::string, std::string>> replace = {
        {"reset_controller: params/reset_controller.yaml",
         "reset_controller: " + dir + "/" + name + "_controller.yaml"},
        {"certify: { delay: ignore }", "certify: { delay: exact }"}};
    if (!stage.empty())
      replace.push_back({"plant_emulator: params/plant_emulator.yaml", "plant_emulator: " + stage});
    return crest::test::Variant("local.yaml", dir + "/" + name + "_deploy.yaml", replace);
  };
  auto launch = [&](const std::string& deploy, const std::string& name) {
    return Crest("launch " + deploy + " --domain 163 --duration-s 0.3 --json --record " + dir +
                 "/" + name + ".csv --run-dir " + dir + "/" + name);
  };
  const auto run = launch(deploy_with("data", data, ""), "data_run");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(
      run.out.find("frequency-domain H_beta on the plant measured in " + dir +
                   "/id/plant.csv (5 to 1428.571429 Hz) with the loop's delay as measured at 20000 "
                   "Hz, latency_budget_samples 0"),
      std::string::npos)
      << run.out;
  EXPECT_EQ(run.out.find("uncertified"), std::string::npos) << run.out;
  // (The model deployed is the stage's, 250 us: the gate compares the model basis with the
  // emulator's continuous model, the hold left out as the continuous certificate leaves it out.)
  const std::string deployed_model =
      Config(dir + "/deployed_model.yaml",
             "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 2.5e-4 }",
             "0.75");
  const auto model_run = launch(deploy_with("model", deployed_model, ""), "model_run");
  ASSERT_EQ(model_run.exit_code, 0) << model_run.out;
  // The loop it ran is the designed one: over the 1 um sine it tracks with the model design's
  // error, to 1 % (rms of e over the first 0.2 s; 0.02 % apart when measured).
  auto rms_error = [](const std::string& record) {
    const auto rows = crest::test::Csv(record);
    double sum = 0.0;
    size_t n = 0;
    for (; n < rows.size() && n < 4000; ++n) sum += std::pow(std::stod(rows[n][5]), 2);
    EXPECT_EQ(n, 4000u) << record;
    return std::sqrt(sum / static_cast<double>(std::max<size_t>(n, 1)));
  };
  const double e_data = rms_error(dir + "/data_run.csv"),
               e_model = rms_error(dir + "/model_run.csv");
  EXPECT_GT(e_model, 0.0);
  EXPECT_NEAR(e_data / e_model, 1.0, 0.01) << e_data << " m rms against " << e_model;

  // 5. A measurement of another stage does not cover the emulated one: the same controller on an
  //    emulator whose stage is 30 % heavier is refused before any process starts (exit 3), naming
  //    the frequency where the two part.
  std::ofstream(dir + "/heavy_stage.yaml")
      << "plant: { numerator: [0.5474], denominator: [0.74334, 0.95, 146.3], delay_s: 2.5e-4 }\n"
      << "encoder_resolution_m: 1.0e-8\n";
  const auto refused = launch(deploy_with("heavy", data, dir + "/heavy_stage.yaml"), "heavy_run");
  EXPECT_EQ(refused.exit_code, 3) << refused.out;
  EXPECT_NE(refused.out.find("was certified on the measurement " + dir +
                             "/id/plant.csv, which is not of the emulator's stage (" + dir +
                             "/heavy_stage.yaml): at 5 Hz"),
            std::string::npos)
      << refused.out;
  EXPECT_EQ(refused.out.find("configured"), std::string::npos) << "a process started";
  // crest simulate and an in-process crest identify of the same deployment make the same check
  // (components::CheckDeployment): before, simulate ran it (exit 0).
  const std::string heavy = dir + "/heavy_deploy.yaml";
  for (const std::string& command : {"simulate " + heavy, "identify " + heavy + " --in-process"}) {
    const auto r = Crest(command + " --json");
    EXPECT_EQ(r.exit_code, 3) << command << "\n" << r.out;
    EXPECT_NE(
        r.out.find("which is not of the emulator's stage (" + dir + "/heavy_stage.yaml): at 5 Hz"),
        std::string::npos)
        << command << "\n"
        << r.out;
  }
  std::filesystem::remove_all(dir);
}

// The checks before any process starts are one set (components::CheckDeployment), made by crest
// simulate, crest identify and crest launch alike: each bad input below is refused by all three
// with the same exit code and the same words, and nothing runs.
TEST(ChecksBeforeStart, SimulateIdentifyAndLaunchRefuseTheSameInputsAlike) {
  const std::string dir = crest::test::TempDir("checks_before_start");
  std::ofstream(dir + "/typo_actuator.yaml") << "device: sim\nlimitt: 5\n";
  std::ofstream(dir + "/wide_actuator.yaml") << "device: sim\nlimit: 10\ndac_range: 20\n";
  // A driver's option it does not know (the driver library's own check: devices/driver_plugin.hpp).
  std::ofstream(dir + "/typo_encoder.yaml")
      << "driver:\n  library: " CREST_TEST_DRIVER "\n  name: test_plugin_encoder\n"
      << "  options: { counts: 7, mass_kgg: 2.5 }\nresolution_m: 1.0e-8\n";
  std::ofstream(dir + "/narrow_stage.yaml") << "plant_from_design: " CREST_SOURCE_DIR
                                               "/deploy/designs/paper_table1.yaml\n"
                                               "encoder_resolution_m: 1.0e-8\ndrive_range: 5\n";
  struct Case {
    std::string name;
    std::vector<std::pair<std::string, std::string>> edits;
    int exit_code;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"typo",
       {{"actuator_output: params/actuator_output.yaml",
         "actuator_output: " + dir + "/typo_actuator.yaml"}},
       2,
       "typo_actuator.yaml:2: unknown key limitt"},
      {"driver_typo",
       {{"encoder_acquisition: params/encoder_acquisition.yaml",
         "encoder_acquisition: " + dir + "/typo_encoder.yaml"}},
       2,
       "typo_encoder.yaml:4: unknown key driver.options.mass_kgg"},
      {"uncertified",
       {{"certify: { delay: ignore }", "certify: { delay: exact }"}},
       3,
       "is certified with the loop's 250 us delay ignored (the paper's choice), not for the loop "
       "as deployed"},
      {"stage",
       {{"actuator_output: params/actuator_output.yaml",
         "actuator_output: " + dir + "/wide_actuator.yaml"},
        {"plant_emulator: params/plant_emulator.yaml",
         "plant_emulator: " + dir + "/narrow_stage.yaml"}},
       2,
       "wide_actuator.yaml: limit 10 is beyond the stage's drive_range 5"},
  };
  for (const Case& c : cases) {
    const std::string deploy =
        crest::test::Variant("local.yaml", dir + "/" + c.name + ".yaml", c.edits);
    for (const std::string& command :
         {"simulate " + deploy, "identify " + deploy + " --in-process --out " + dir + "/id",
          "launch " + deploy + " --domain 164 --run-dir " + dir + "/" + c.name + "_run"}) {
      const auto r = Crest(command);
      EXPECT_EQ(r.exit_code, c.exit_code) << command << "\n" << r.out;
      EXPECT_NE(r.out.find(c.says), std::string::npos) << command << "\n" << r.out;
      EXPECT_EQ(r.out.find("configured"), std::string::npos) << "a process started: " << command;
    }
  }
}

}  // namespace
