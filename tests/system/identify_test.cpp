// crest identify: through the five processes of deploy/local.yaml in lockstep and in process, the
// same numbers to the bit; a design config alone in process; bad excitations refused before
// anything is injected. Domain 68.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/run_command.hpp"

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

}  // namespace
