// crest identify: through the five processes of deploy/local.yaml in lockstep and in process, the
// same numbers to the bit; a design config alone in process; bad excitations refused before
// anything is injected. Domain 68.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

using crest::test::Crest;
namespace fs = std::filesystem;

const std::string kLocal = CREST_SOURCE_DIR "/deploy/local.yaml";
const std::string kDesign = CREST_SOURCE_DIR "/deploy/designs/paper_table1.yaml";
// Five lines from 20 Hz to 1 kHz, two periods (at least 20 ms) to settle and two to measure.
const std::string kGrid = " --f-min-hz 20 --f-max-hz 1000 --points 5 --settle-s 0.02 --cycles 2";

nlohmann::json Summary(const std::string& dir) {
  std::ifstream in(dir + "/identification.json");
  return nlohmann::json::parse(in);
}

TEST(Identify, DistributedAndInProcessGiveTheSameNumbersToTheBit) {
  const std::string a = crest::test::TempDir("identify_distributed"),
                    b = crest::test::TempDir("identify_in_process");
  const auto d = Crest("identify " + kLocal + kGrid + " --domain 68 --out " + a);
  ASSERT_EQ(d.exit_code, 0) << d.out;
  const auto p = Crest("identify " + kLocal + kGrid + " --in-process --out " + b);
  ASSERT_EQ(p.exit_code, 0) << p.out;
  const auto ja = Summary(a), jb = Summary(b);
  EXPECT_EQ(ja["run"], "distributed");
  EXPECT_EQ(jb["run"], "in-process");
  ASSERT_EQ(ja["points"].size(), 5u);
  EXPECT_EQ(ja["points"], jb["points"]);  // every S, T, L, coherence and harmonic, exactly
  EXPECT_EQ(ja["crossover_hz"], jb["crossover_hz"]);
  for (const char* f : {"/identification.csv", "/identification.svg", "/identifier.yaml",
                        "/loop.csv", "/launch.json"})
    EXPECT_TRUE(fs::exists(a + f)) << f;
  // The identifier published every line on frequency_response as it completed, with the very T.
  std::ifstream launch_in(a + "/launch.json");
  const auto launch = nlohmann::json::parse(launch_in);
  ASSERT_EQ(launch["frequency_response"].size(), 5u) << launch.dump(2);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(launch["frequency_response"][i]["index"].get<size_t>(), i);
    EXPECT_EQ(launch["frequency_response"][i]["t"], ja["points"][i]["t"]) << i;
  }
  // The reset loop against its describing function: within 1.5 dB where y moves more than a count.
  for (const auto& pt : ja["points"]) {
    if (pt["coherence"].get<double>() < 0.99) continue;
    EXPECT_NEAR(pt["s_db"].get<double>(), pt["predicted_s_db"].get<double>(), 1.5) << pt.dump();
  }
  ASSERT_FALSE(ja["crossover_hz"].is_null());
  EXPECT_NEAR(ja["crossover_hz"].get<double>(), 100.0, 10.0);
  // The terminal's table shows the unwrapped phases of identification.json (arg L, column 7).
  std::stringstream table(p.out.substr(p.out.find("f (Hz)")));
  std::string line;
  std::getline(table, line);
  for (size_t i = 0; i < 5 && std::getline(table, line); ++i) {
    std::stringstream row(line);
    double column[8];
    for (double& c : column) row >> c;
    EXPECT_NEAR(column[6], ja["points"][i]["l_deg"].get<double>(), 0.05) << line;
  }
}

TEST(Identify, AMultisineAlsoGivesTheSameNumbersDistributedAndInProcess) {
  const std::string a = crest::test::TempDir("identify_ms_distributed"),
                    b = crest::test::TempDir("identify_ms_in_process");
  const std::string grid =
      " --method multisine --f-min-hz 20 --f-max-hz 1000 --points 5 --periods 4 --discard-periods "
      "1";
  const auto d = Crest("identify " + kLocal + grid + " --domain 69 --out " + a);
  ASSERT_EQ(d.exit_code, 0) << d.out;
  const auto p = Crest("identify " + kLocal + grid + " --in-process --out " + b);
  ASSERT_EQ(p.exit_code, 0) << p.out;
  const auto ja = Summary(a), jb = Summary(b);
  ASSERT_EQ(ja["points"].size(), 5u);
  EXPECT_EQ(ja["points"], jb["points"]);
  // deploy/local.yaml's controller resets: the multisine says so.
  ASSERT_EQ(ja["warnings"].size(), 1u);
  EXPECT_NE(ja["warnings"][0].get<std::string>().find("resets"), std::string::npos);
}

TEST(Identify, ASweepAlsoGivesTheSameNumbersDistributedAndInProcess) {
  for (const std::string estimator : {"dft", "welch"}) {
    const std::string a = crest::test::TempDir("identify_sweep_distributed_" + estimator),
                      b = crest::test::TempDir("identify_sweep_in_process_" + estimator);
    const std::string grid =
        " --method sweep --f-min-hz 20 --f-max-hz 1000 --points 5 --sweep-s 0.1 --periods 3 "
        "--discard-periods 1 --estimator " +
        estimator;
    const auto d = Crest("identify " + kLocal + grid + " --domain " +
                         (estimator == "dft" ? "70" : "71") + " --out " + a);
    ASSERT_EQ(d.exit_code, 0) << d.out;
    const auto p = Crest("identify " + kLocal + grid + " --in-process --out " + b);
    ASSERT_EQ(p.exit_code, 0) << p.out;
    const auto ja = Summary(a), jb = Summary(b);
    ASSERT_EQ(ja["points"].size(), 5u) << estimator;
    EXPECT_EQ(ja["points"], jb["points"]) << estimator;
    EXPECT_DOUBLE_EQ(ja["excitation_s"].get<double>(), 0.3);
  }
}

// A linear grid f_k = k f_1: a line's odd harmonics are lines of the grid too.
TEST(Identify, ALinearGridPutsTheHarmonicsOnLines) {
  const std::string dir = crest::test::TempDir("identify_linear");
  const auto r =
      Crest("identify " + kDesign +
            " --grid linear --f-min-hz 50 --points 7 --settle-s 0.05 --png --json --out " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["points"].size(), 7u);
  for (size_t i = 0; i < 7; ++i)
    EXPECT_DOUBLE_EQ(j["points"][i]["frequency_hz"].get<double>(),
                     50.0 * static_cast<double>(i + 1));
  EXPECT_TRUE(fs::exists(dir + "/identification.png"));
}

TEST(Identify, ADesignConfigRunsInProcess) {
  const std::string dir = crest::test::TempDir("identify_design");
  const auto r =
      Crest("identify " + kDesign +
            " --f-min-hz 5 --f-max-hz 500 --points 4 --settle-s 0.05 --json --out " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["run"], "in-process");
  EXPECT_EQ(j["points"].size(), 4u);
  EXPECT_GT(j["min_coherence"].get<double>(), 0.99);
}

TEST(Identify, BadExcitationsAreRefusedBeforeAnythingIsInjected) {
  const std::string dir = crest::test::TempDir("identify_bad");
  auto refused = [&](const std::string& args, const std::string& what) {
    const auto r = Crest("identify " + args + " --out " + dir);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(what), std::string::npos)
        << args << ": the message should say " << what << ":\n"
        << r.out;
    EXPECT_FALSE(fs::exists(dir + "/identification.json")) << args;
  };
  refused(kDesign + " --f-max-hz 12000", "Nyquist");
  refused(kDesign + " --amplitude-m 1e-3", "limit");
  refused(kDesign + " --method chirp", "stepped, sweep or multisine");
  refused(kDesign + " --estimator welch", "for --method sweep only");
  refused(kDesign + " --preset lab", "the one preset is paper");
  refused(kDesign + " --method multisine --periods 2 --discard-periods 2", "periods");
  refused(kDesign + " --points 1", "--points 1");
  refused(kDesign + " --f-min-hz 1 --f-max-hz 1000 --points 4", "at least 2 points per decade");
  refused(kDesign + " --method multisine --f-min-hz 10 --f-max-hz 30 --points 8",
          "do not fit a period");
  refused(kDesign + " --f-min-hz 0", "--f-min-hz: 0 is outside (0, 10000000]");
}

// The stage (2.5 kg on flexures, 8 Hz, damping 0.02, 150 us delay, crossover 150 Hz) at
// 10 kHz with one sample of budget, on the emulator's 10 nm encoder and 16-bit DAC (10 V range).
std::string StageConfig(const std::string& dir) {
  const std::string file = dir + "/stage.yaml";
  std::ofstream(file)
      << "plant: { numerator: [1.0], denominator: [2.5, 2.5132741, 6316.5467], delay_s: 1.5e-4 }\n"
         "design: { phase_margin_deg: 45, crossover_hz: 150, lead_corner_hz: 10, lag_corner_hz: "
         "1500,\n          integrator_corner_hz: 15, lowpass_corner_hz: 1500, "
         "include_delay_in_design: true }\n"
         "reset: { strategy: lag, gamma: 0.5, p: 1 }\nsample_rate_hz: 10000\n"
         "latency_budget_samples: 1\n";
  return file;
}

// The plant as the controller sees it: P(j w) with its delay, the budget's sample and the hold's
// half sample and sinc gain (aliasing left out: below 0.01 dB up to 2 kHz for this plant).
std::complex<double> StageSeen(double hz) {
  const double w = 2.0 * M_PI * hz, t = 1e-4;
  const std::complex<double> s(0.0, w);
  const double sinc = hz * t > 0.0 ? std::sin(M_PI * hz * t) / (M_PI * hz * t) : 1.0;
  return 1.0 / (2.5 * s * s + 2.5132741 * s + 6316.5467) *
         std::exp(std::complex<double>(0.0, -w * (1.5e-4 + t + t / 2.0))) * sinc;
}

// Around the 8 Hz resonance the stage needs almost no drive: at the default 100 nm the drive spans
// 0.05 to 0.9 steps of the DAC, and P = T/(C S) was 7 to 9 deg off there with coherence
// 0.99999999 (wrong the same way every period). Every line is now dropped with that reason and the
// run exits 3, keeping what it measured; --amplitude-m auto raises each line until the drive spans
// 8 steps, and the plant is then within 0.5 dB and 3 deg.
TEST(IdentifyQuality, LinesBelowADacStepAreDroppedAndAutoAmplitudesMeasureTheResonance) {
  const std::string dir = crest::test::TempDir("identify_quality");
  const std::string config = StageConfig(dir);
  const std::string band = " --f-min-hz 6 --f-max-hz 10 --points 20";
  const auto bad = Crest("identify " + config + band + " --out " + dir + "/default");
  EXPECT_EQ(bad.exit_code, 3) << bad.out;
  EXPECT_NE(bad.out.find("only 0 of 20 lines are good enough for plant.csv"), std::string::npos)
      << bad.out;
  EXPECT_NE(bad.out.find("8.064516129 Hz: the drive spans 0.05 DAC steps (at least 3)"),
            std::string::npos)
      << bad.out;
  EXPECT_FALSE(fs::exists(dir + "/default/plant.csv"));
  const auto kept = Summary(dir + "/default");
  EXPECT_EQ(kept["points"].size(), 20u);  // nothing measured is lost
  EXPECT_EQ(kept["dropped_lines"].size(), 20u);
  EXPECT_TRUE(kept["plant_file"].is_null());

  const auto good =
      Crest("identify " + config + band + " --amplitude-m auto --out " + dir + "/auto");
  ASSERT_EQ(good.exit_code, 0) << good.out;
  const auto [db, deg, lines] = crest::test::AgainstPlant(dir + "/auto/plant.csv", StageSeen);
  EXPECT_EQ(lines, 20u);
  EXPECT_LT(db, 0.5);
  EXPECT_LT(deg, 3.0);
  const auto j = Summary(dir + "/auto");
  ASSERT_EQ(j["amplitude_auto"].size(), 20u);
  for (const auto& a : j["amplitude_auto"]) EXPECT_EQ(a["set_by"], "counts") << a;
  EXPECT_TRUE(j["dropped_lines"].empty()) << j["dropped_lines"];
}

// 2 Hz to 2 kHz: at 100 nm the lines above 600 Hz move the stage by less than 2 encoder counts
// (1000 Hz: 0.79 counts, 0.9 dB off) and are dropped by name; the run keeps the 16 good ones of 30.
// With auto the high lines are limited by the drive (half the actuator's limit), which the summary
// says, and plant.csv is within 0.5 dB and 3 deg everywhere it has a line.
TEST(IdentifyQuality, TheWideBandKeepsTheGoodLinesAndAutoStaysWithinTheDrive) {
  const std::string dir = crest::test::TempDir("identify_quality_wide");
  const std::string config = StageConfig(dir);
  const std::string band = " --f-min-hz 2 --f-max-hz 2000 --points 30";
  const auto plain = Crest("identify " + config + band + " --out " + dir + "/default");
  ASSERT_EQ(plain.exit_code, 0) << plain.out;
  EXPECT_NE(plain.out.find("dropped 1000 Hz: y spans 0.79 encoder counts (at least 3)"),
            std::string::npos)
      << plain.out;
  const auto [db0, deg0, lines0] = crest::test::AgainstPlant(dir + "/default/plant.csv", StageSeen);
  EXPECT_EQ(lines0, 16u);
  EXPECT_LT(db0, 0.5);
  EXPECT_LT(deg0, 3.0);

  const auto best =
      Crest("identify " + config + band + " --amplitude-m auto --out " + dir + "/auto");
  ASSERT_EQ(best.exit_code, 0) << best.out;
  const auto [db, deg, lines] = crest::test::AgainstPlant(dir + "/auto/plant.csv", StageSeen);
  EXPECT_GE(lines, 23u);
  EXPECT_LT(db, 0.5);
  EXPECT_LT(deg, 3.0);
  const auto j = Summary(dir + "/auto");
  int by_drive = 0;
  for (const auto& a : j["amplitude_auto"]) by_drive += a["set_by"] == "drive limit";
  EXPECT_GE(by_drive, 4);
}

// An excitation that would drive the stage beyond the supervisor's travel (here 20 um: a small
// stage) is refused before the run, naming the line and the motion; nothing is started. The drive
// it needs (about 267 per m at 5 Hz) is far within the actuator's limit.
TEST(IdentifyRealtime, AnExcitationBeyondTheTravelIsRefusedBeforeTheRun) {
  const std::string dir = crest::test::TempDir("identify_travel");
  std::ofstream(dir + "/controller.yaml")
      << "controller: { design: " CREST_SOURCE_DIR
         "/deploy/designs/paper_table1.yaml }\n"
         "reference: { kind: sine, amplitude_m: 1.0e-6, frequency_hz: 10, duration_s: 0.2 }\n"
         "excitation_from_identifier: true\ntravel_m: 2.0e-5\n";
  const std::string deploy =
      crest::test::Variant("local.yaml", dir + "/deploy.yaml",
                           {{"reset_controller: params/reset_controller.yaml",
                             "reset_controller: " + dir + "/controller.yaml"}});
  const auto r =
      Crest("identify " + deploy +
            " --f-min-hz 5 --f-max-hz 10 --points 2 --amplitude-m 3e-5 --out " + dir + "/id");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--amplitude-m 3e-05: at 5 Hz the stage would move"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("beyond the supervisor's travel of 2e-05 m"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/id/identification.json"));
}

}  // namespace
