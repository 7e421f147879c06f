// A loop that can be trusted with a stage (issue 13), multi-process, each test on its own domain:
// commands bound to their sample (logical execution time), realtime runs replayed byte for byte,
// and every process's death ending in the latched safe drive.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

using crest::test::Crest;
using crest::test::Csv;
using crest::test::kDeploy;
using crest::test::Lines;
using crest::test::RunCommand;
using crest::test::StartRealtimeRun;
using crest::test::Text;
using crest::test::TwoHosts;
using crest::test::Variant;
using crest::test::WaitForExitCode;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

// Rows of emulator_record.csv: k, late_us, command, command_k, safe, miss.
enum Column { kK, kLateUs, kCommand, kCommandK, kSafe, kMiss };

// Every row applies the command of its own tick k - D or, on a miss, holds the value before;
// never an earlier command, never an older one, never one that came after its tick. Returns the
// misses.
size_t ExpectEveryCommandOnItsTick(const std::vector<std::vector<std::string>>& periods, long d) {
  size_t misses = 0;
  for (size_t i = 0; i < periods.size(); ++i) {
    const auto& row = periods[i];
    EXPECT_EQ(row.size(), 6u) << i;
    if (row.size() != 6u) return misses;
    const long long k = std::stoll(row[kK]), command_k = std::stoll(row[kCommandK]);
    EXPECT_EQ(k, static_cast<long long>(i));
    if (row[kSafe] != "0") {
      EXPECT_EQ(command_k, -1) << i;  // the safe drive, no command
    } else if (row[kMiss] == "1") {
      ++misses;
      EXPECT_LT(command_k, k - d) << i;
      if (i > 0) {
        EXPECT_EQ(row[kCommand], periods[i - 1][kCommand]) << i;  // held
      }
    } else if (k < d) {
      EXPECT_EQ(command_k, -1) << i;
    } else {
      EXPECT_EQ(command_k, k - d) << i;
    }
  }
  return misses;
}

TEST(Replay, ARealtimeRunOfFiveProcessesIsReproducedByteForByte) {
  const std::string dir = crest::test::TempDir("replay_five");
  const auto run = Crest("launch " + kDeploy + "/local-realtime.yaml --domain 143 --duration-s 1 " +
                         "--record " + dir + "/loop.csv --run-dir " + dir);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const size_t misses = ExpectEveryCommandOnItsTick(Csv(dir + "/emulator_record.csv"), 2);
  // The same command line as the run's (its --duration-s), and the record of its stage.
  const auto replay =
      Crest("simulate " + kDeploy + "/local-realtime.yaml --duration-s 1 --replay " + dir +
            " --record " + dir + "/replay.csv");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  EXPECT_EQ(Lines(dir + "/loop.csv"), 4001u);
  EXPECT_TRUE(Text(dir + "/replay.csv") == Text(dir + "/loop.csv"));
  std::cout << "replayed a realtime run of 4000 samples with " << misses
            << " deadline misses byte for byte\n";
}

TEST(Replay, AStalledControllerIsReplayedMissesTripAndAllAndNoCommandOlderThanItsTickApplies) {
  const std::string dir = crest::test::TempDir("replay_sigstop");
  const pid_t controller = StartRealtimeRun(dir, 144, "controller");
  ASSERT_GT(controller, 0) << Text(dir + "/out");
  ASSERT_EQ(kill(controller, SIGSTOP), 0);
  std::this_thread::sleep_for(500ms);
  ASSERT_EQ(kill(controller, SIGCONT), 0);
  EXPECT_EQ(WaitForExitCode(dir), "1\n");
  const std::string out = Text(dir + "/out");
  EXPECT_NE(out.find("stage watchdog: no drive command for its tick 100 ticks in a row"),
            std::string::npos)
      << out;
  const auto periods = Csv(dir + "/emulator_record.csv");
  const size_t misses = ExpectEveryCommandOnItsTick(periods, 2);
  EXPECT_GE(misses, 99u);  // the 99 before the trip at least
  size_t safe_at = 0;
  for (size_t i = 0; i < periods.size() && safe_at == 0; ++i)
    if (periods[i][kSafe] != "0") safe_at = i;
  ASSERT_GT(safe_at, 0u);
  for (size_t i = safe_at; i < periods.size(); ++i) ASSERT_EQ(periods[i][kSafe], "1") << i;

  // The replay: the same ticks miss, the same tick trips; the loop's record up to where the
  // realtime one ends (the controller was stopped when the run ended) is the same, byte for byte.
  const auto replay = Crest("simulate " + kDeploy + "/local-realtime.yaml --replay " + dir +
                            " --record " + dir + "/replay.csv");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  const std::string recorded = Text(dir + "/loop.csv.partial"),
                    replayed = Text(dir + "/replay.csv");
  ASSERT_GT(Lines(dir + "/loop.csv.partial"), 4000u);
  ASSERT_GE(replayed.size(), recorded.size());
  EXPECT_TRUE(replayed.substr(0, recorded.size()) == recorded);
  std::cout << "stalled run: " << misses << " misses, safe from tick " << safe_at << ", "
            << Lines(dir + "/loop.csv.partial") - 1 << " samples replayed byte for byte\n";
}

TEST(Replay, AReplayOfAnotherRunIsRefusedNamingTheTick) {
  const std::string dir = crest::test::TempDir("replay_wrong");
  std::ofstream(dir + "/emulator_record.csv")
      << "k,late_us,command,command_k,safe,miss\n0,1,0,-1,0,0\n1,1,0,-1,0,0\n2,1,0.5,0,0,0\n";
  const auto r = Crest("simulate " + kDeploy + "/local-realtime.yaml --replay " + dir);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("emulator_record.csv: tick 2 applied 0.5 (its command) in the run, but 0"),
            std::string::npos)
      << r.out;
  std::ofstream(dir + "/emulator_record.csv") << "k,late_us,command,command_k,safe,miss\n0,1,x\n";
  const auto bad = Crest("simulate " + kDeploy + "/local-realtime.yaml --replay " + dir);
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("emulator_record.csv:2: expected tick 0 with 6 columns"),
            std::string::npos)
      << bad.out;
}

TEST(LatencyBudget, CommandKDrivesTheStageAtKPlusDInLockstepAndInSimulateAlike) {
  const std::string dir = crest::test::TempDir("budget_lockstep");
  // D = 3 on local.yaml (lockstep, 20 kHz): five processes and crest simulate agree byte for byte.
  const std::string with_d =
      Variant("local.yaml", dir + "/d3.yaml",
              {{"duration_s: 1.2", "duration_s: 1.2\nlatency_budget_samples: 3"}});
  const auto launch = Crest("launch " + with_d + " --domain 145 --duration-s 0.2 --record " + dir +
                            "/launch.csv --run-dir " + dir);
  ASSERT_EQ(launch.exit_code, 0) << launch.out;
  const auto sim = Crest("simulate " + with_d + " --duration-s 0.2 --record " + dir + "/sim.csv");
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  EXPECT_EQ(Lines(dir + "/launch.csv"), 4001u);
  EXPECT_TRUE(Text(dir + "/launch.csv") == Text(dir + "/sim.csv"));
  // The same loop as D = 0 with a plant 3 samples (150 us) slower: 250 us + 150 us = 400 us.
  std::ofstream(dir + "/slow_plant.yaml")
      << "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 4.0e-4 }\n";
  const std::string slower = Variant("local.yaml", dir + "/slow.yaml",
                                     {{"plant_emulator: params/plant_emulator.yaml",
                                       "plant_emulator: " + dir + "/slow_plant.yaml"}});
  const auto slow = Crest("simulate " + slower + " --duration-s 0.2 --record " + dir + "/slow.csv");
  ASSERT_EQ(slow.exit_code, 0) << slow.out;
  EXPECT_TRUE(Text(dir + "/slow.csv") == Text(dir + "/sim.csv"));
  // And not the loop without the budget (the test could not tell otherwise).
  const auto plain =
      Crest("simulate " + kDeploy + "/local.yaml --duration-s 0.2 --record " + dir + "/plain.csv");
  ASSERT_EQ(plain.exit_code, 0) << plain.out;
  EXPECT_FALSE(Text(dir + "/plain.csv") == Text(dir + "/sim.csv"));
}

TEST(LatencyBudget, AControllerDesignedForAnotherDelayIsRefusedNamingBoth) {
  const std::string dir = crest::test::TempDir("budget_refused");
  // The slower plant of the test above with D = 0: the controller is designed at start-up for
  // the design config's 250 us, the loop has 400 us.
  std::ofstream(dir + "/slow_plant.yaml")
      << "plant: { numerator: [0.5474], denominator: [0.5718, 0.95, 146.3], delay_s: 4.0e-4 }\n";
  const std::string slower = Variant("local.yaml", dir + "/slow.yaml",
                                     {{"plant_emulator: params/plant_emulator.yaml",
                                       "plant_emulator: " + dir + "/slow_plant.yaml"}});
  const auto r = Crest("launch " + slower + " --domain 146 --duration-s 0.1 --run-dir " + dir);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("was designed for a total delay of 0.00025 s, the deployment's loop has "
                       "0.0004 s (the emulator's plant delay 0.0004 s in " +
                       dir + "/slow_plant.yaml plus latency_budget_samples 0 at 20000 Hz)"),
            std::string::npos)
      << r.out;
  // A controller file made for D = 0, in a deployment with D = 2.
  const auto design =
      Crest("design " + kDeploy + "/designs/paper_table1.yaml --out " + dir + "/design");
  ASSERT_EQ(design.exit_code, 0) << design.out;
  std::ofstream(dir + "/controller.yaml")
      << "controller: { file: " << dir << "/design/controller.json }\n";
  const std::string budget =
      Variant("local.yaml", dir + "/budget.yaml",
              {{"duration_s: 1.2", "duration_s: 1.2\nlatency_budget_samples: 2"},
               {"reset_controller: params/reset_controller.yaml",
                "reset_controller: " + dir + "/controller.yaml"}});
  const auto b = Crest("launch " + budget + " --domain 146 --duration-s 0.1 --run-dir " + dir);
  EXPECT_EQ(b.exit_code, 2) << b.out;
  EXPECT_NE(b.out.find("controller.json was designed for a latency budget of 0 samples, the "
                       "deployment's "
                       "is 2 (latency_budget_samples)"),
            std::string::npos)
      << b.out;
}

// kill -9 of one process of a realtime run: the stage ends in its safe drive within the
// actuator's watchdog_periods (200) + 2 ticks of the last command, the run exits 1 naming the
// process, and no process of the run is left after 2 s.
void KillOneProcess(const std::string& process, int domain) {
  const std::string dir = crest::test::TempDir("kill_" + process);
  const pid_t pid = StartRealtimeRun(dir, domain, process);
  ASSERT_GT(pid, 0) << Text(dir + "/out");
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  EXPECT_EQ(WaitForExitCode(dir), "1\n");
  const std::string out = Text(dir + "/out");
  EXPECT_NE(out.find("process " + process + " died before the run finished (killed by signal 9"),
            std::string::npos)
      << out;
  std::this_thread::sleep_for(2s);
  // (The bracket keeps the pattern from matching the shell that runs pgrep.)
  const auto left = RunCommand("pgrep -f -- '--domai[n] " + std::to_string(domain) + " '");
  EXPECT_NE(left.exit_code, 0) << "processes left: " << left.out;
  if (process == "emulator") return;  // the stage itself is gone: nothing is driven
  const auto periods = Csv(dir + "/emulator_record.csv");
  size_t last_command_at = 0, safe_at = 0;
  long long last_k = -1;
  for (size_t i = 0; i < periods.size() && safe_at == 0; ++i) {
    if (periods[i][kSafe] != "0")
      safe_at = i;
    else if (std::stoll(periods[i][kCommandK]) > last_k)
      last_k = std::stoll(periods[i][kCommandK]), last_command_at = i;
  }
  if (process == "identifier") {
    // Not in the loop: the run stops (a process died), the stage gets its stop value.
    ASSERT_GT(safe_at, 0u) << out;
    EXPECT_EQ(periods[safe_at][kSafe], "2");
    return;
  }
  ASSERT_GT(safe_at, 0u) << "never safe after the kill of " << process;
  EXPECT_LE(safe_at - last_command_at, 200u + 2u) << process;
  for (size_t i = safe_at; i < periods.size(); ++i) ASSERT_NE(periods[i][kSafe], "0") << i;
  std::cout << "kill -9 " << process << ": the stage safe " << safe_at - last_command_at
            << " ticks after the last command\n";
}

TEST(KillNine, OfTheEmulator) { KillOneProcess("emulator", 147); }
TEST(KillNine, OfTheEncoder) { KillOneProcess("encoder", 148); }
TEST(KillNine, OfTheController) { KillOneProcess("controller", 149); }
TEST(KillNine, OfTheActuator) { KillOneProcess("actuator", 150); }
TEST(KillNine, OfTheIdentifier) { KillOneProcess("identifier", 151); }

TEST(Replay, TheLabAcrossTwoNamespacesWithTheControllerFarAwayIsReplayedByteForByte) {
  const TwoHosts hosts;
  if (!hosts.ok())
    GTEST_SKIP() << "cannot create network namespaces here (needs root and iproute2)";
  const std::string dir = crest::test::TempDir("replay_two_hosts");
  const std::string lab =
      Variant("lab-two-hosts.yaml", dir + "/lab.yaml",
              {{"mode: lockstep", "mode: realtime"},
               {"sample_rate_hz: 20000",
                "sample_rate_hz: 4000\ndeadline_periods: 100\nlatency_budget_samples: 4"},
               {"      controller: { bus: cyclonedds, components: [reset_controller] }\n", ""},
               {"      identifier: { bus: cyclonedds, components: [frequency_identifier] }",
                "      identifier: { bus: cyclonedds, components: [frequency_identifier] }\n"
                "      controller: { bus: cyclonedds, components: [reset_controller] }"},
               {"params/reset_controller.yaml", "params/realtime/reset_controller.yaml"},
               {"params/actuator_output.yaml", "params/realtime/actuator_output.yaml"},
               {"params/frequency_identifier.yaml", "params/realtime/frequency_identifier.yaml"},
               TwoHosts::Addresses()[0],
               TwoHosts::Addresses()[1]});
  const std::string launch = std::string(CREST_EXECUTABLE) + " launch " + lab +
                             " --domain 107 --duration-s 1 --run-dir " + dir;
  const auto r = RunCommand(
      hosts.InStage(launch + "/stage --host stage --record " + dir + "/stage.csv") + " > " + dir +
      "/stage.out 2>&1 & " + hosts.InAnalysis(launch + "/analysis --host analysis") + " > " + dir +
      "/analysis.out 2>&1; a=$?; wait $!; s=$?; echo $s $a");
  ASSERT_EQ(r.out, "0 0\n") << Text(dir + "/stage.out") << Text(dir + "/analysis.out");
  // Commands computed on the far host still land on tick k + D (D = 4: the link's hops take more
  // than the local ones).
  const size_t misses = ExpectEveryCommandOnItsTick(Csv(dir + "/stage/emulator_record.csv"), 4);
  const auto replay = Crest("simulate " + lab + " --duration-s 1 --replay " + dir +
                            "/stage --record " + dir + "/replay.csv");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  EXPECT_EQ(Lines(dir + "/stage.csv"), 4001u);
  EXPECT_TRUE(Text(dir + "/replay.csv") == Text(dir + "/stage.csv"));
  std::cout << "two hosts, the controller on the far one: " << misses
            << " misses, replayed byte for byte\n";
}

}  // namespace
