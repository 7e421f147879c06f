// crest identify of a realtime deployment: the five processes on the wall clock, the plant from
// the stage's record. In realtime_test (SERIAL): a second test on 2 cores starves the loop, and the
// identification then refuses its lines, as it should, but the test is about the plant. Domain 69.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "support/driver_stage.hpp"
#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

using crest::test::Crest;

nlohmann::json Summary(const std::string& dir) {
  std::ifstream in(dir + "/identification.json");
  return nlohmann::json::parse(in);
}

using crest::test::PaperStage;

// The realtime deployment (five processes on the wall clock at 4 kHz, a certified lag reset
// controller, p = 0.8, gamma = 0.5, two samples of latency budget) identified while it runs: the
// plant comes from the stage's record (y over the drive the stage applied), so it is written for
// the resetting controller too, and it is the emulator's exact sampled plant within 0.5 dB and 3
// deg on every line it keeps, missed deadlines and all (with Table I: within 0.02 dB and 0.2 deg
// from 20 to 444 Hz, checked with scipy's zero-order-hold discretisation too). The lines the
// quality checks refuse are named (above the 50 Hz crossover the reset loop's response is not
// always periodic: 211 Hz had coherence 0.51 once). Before: "crest identify runs lockstep
// deployments (mode is realtime)".
TEST(IdentifyRealtime, TheStageRecordGivesThePlantUnderTheResetController) {
  const std::string dir = crest::test::TempDir("identify_realtime");
  // The shipped realtime example runs the certified realtime design
  // (deploy/designs/realtime_4khz.yaml: 44.6 deg as it runs, where Table I has 21.5 deg and a
  // burst of missed deadlines drove it to 160 times the drive limit in one CI run): a loop that
  // survives this host's stalls is what is identified.
  crest::test::TolerantRealtime(dir);
  const std::string deploy =
      crest::test::Variant("local-realtime.yaml", dir + "/certified.yaml",
                           {{"deadline_periods: 800", "deadline_periods: 2000"},
                            {"actuator_output: params/realtime/actuator_output.yaml",
                             "actuator_output: " + dir + "/tolerant_actuator.yaml"}});
  const auto r =
      Crest("identify " + deploy +
            " --f-min-hz 10 --f-max-hz 150 --points 6 --settle-s 0.3 --cycles 8 --amplitude-m "
            "2e-6 --domain 69 --out " +
            dir + "/id");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = Summary(dir + "/id");
  EXPECT_EQ(j["mode"], "realtime");
  EXPECT_EQ(j["plant_from"], "the stage record: Y over the drive the stage applied");
  for (const auto& d : j["dropped_lines"])
    EXPECT_FALSE(d["reason"].get<std::string>().empty()) << d;
  const auto [db, deg, lines] =
      crest::test::AgainstPlant(dir + "/id/plant.csv", PaperStage(4000.0));
  EXPECT_GE(lines, 4u);
  EXPECT_EQ(lines + j["dropped_lines"].size(), 6u);
  EXPECT_LT(db, 0.5);
  EXPECT_LT(deg, 3.0);
  const auto rows = crest::test::Csv(dir + "/id/plant.csv");
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(std::stod(rows.front()[0]), 10.0);
  EXPECT_GE(std::stod(rows.back()[0]), 60.0);
}

}  // namespace
