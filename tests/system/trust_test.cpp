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

#include "runtime/status_seal.hpp"
#include "support/driver_stage.hpp"
#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

using crest::test::Crest;
using crest::test::Csv;
using crest::test::FirstSafeTick;
using crest::test::kDeploy;
using crest::test::Lines;
using crest::test::RunCommand;
using crest::test::RunWithTheControllerStalled;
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

// crest simulate of local-realtime.yaml with the command line of a 1 s run (its --duration-s) and
// the record of the run's stage reproduces the run's loop.csv byte for byte.
void ExpectTheReplayIsTheRun(const std::string& dir) {
  const auto replay =
      Crest("simulate " + kDeploy + "/local-realtime.yaml --duration-s 1 --replay " + dir +
            " --record " + dir + "/replay.csv");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  EXPECT_EQ(Lines(dir + "/loop.csv"), 4001u);
  EXPECT_TRUE(Text(dir + "/replay.csv") == Text(dir + "/loop.csv"));
}

TEST(Replay, ARealtimeRunOfFiveProcessesIsReproducedByteForByte) {
  const std::string dir = crest::test::TempDir("replay_five");
  const auto run = Crest("launch " + kDeploy + "/local-realtime.yaml --domain 143 --duration-s 1 " +
                         "--record " + dir + "/loop.csv --run-dir " + dir);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const size_t misses = ExpectEveryCommandOnItsTick(Csv(dir + "/emulator_record.csv"), 2);
  ExpectTheReplayIsTheRun(dir);
  std::cout << "replayed a realtime run of 4000 samples with " << misses
            << " deadline misses byte for byte\n";
}

TEST(Replay, AStalledControllerIsReplayedMissesTripAndAllAndNoCommandOlderThanItsTickApplies) {
  const std::string dir = crest::test::TempDir("replay_sigstop");
  const auto run = RunWithTheControllerStalled(dir, 144);
  EXPECT_EQ(run.exit_code, "1\n") << run.out;
  EXPECT_NE(run.out.find("stage watchdog: no drive command for its tick 800 ticks in a row"),
            std::string::npos)
      << run.out;
  const auto periods = Csv(dir + "/emulator_record.csv");
  const size_t misses = ExpectEveryCommandOnItsTick(periods, 2);
  EXPECT_GE(misses, 799u);  // the 99 before the trip at least
  const size_t safe_at = FirstSafeTick(periods);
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
  // Its certificate does not cover this loop (designed for 250 us): crest simulate refuses it as
  // crest launch does (next test), unless allowed; the loop is the point here.
  const auto slow = Crest("simulate " + slower + " --duration-s 0.2 --allow-uncertified --record " +
                          dir + "/slow.csv");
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
  EXPECT_EQ(r.exit_code, 3) << r.out;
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
  EXPECT_EQ(b.exit_code, 3) << b.out;
  EXPECT_NE(b.out.find("controller.json was designed for a latency budget of 0 samples, the "
                       "deployment's "
                       "is 2 (latency_budget_samples)"),
            std::string::npos)
      << b.out;
}

// kill -9 of one process of a realtime run: the stage ends in its safe drive within the
// stage's deadline_periods (800) + 2 ticks of the last command, the run exits 1 naming the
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
  EXPECT_LE(safe_at - last_command_at, 800u + 2u) << process;
  for (size_t i = safe_at; i < periods.size(); ++i) ASSERT_NE(periods[i][kSafe], "0") << i;
  std::cout << "kill -9 " << process << ": the stage safe " << safe_at - last_command_at
            << " ticks after the last command\n";
}

TEST(KillNine, OfTheEmulator) { KillOneProcess("emulator", 147); }
TEST(KillNine, OfTheEncoder) { KillOneProcess("encoder", 148); }
TEST(KillNine, OfTheController) { KillOneProcess("controller", 149); }
TEST(KillNine, OfTheActuator) { KillOneProcess("actuator", 150); }
TEST(KillNine, OfTheIdentifier) { KillOneProcess("identifier", 151); }

// An attack on a realtime run under way (3 s of deploy/local-realtime.yaml) by a participant that
// knows the run's partition (it is in the discovery traffic): the attacker's samples never reach
// the stage (its record has no trace of the forged value), the loop runs on untripped, and the run
// ends not ok, naming the dropped samples.
void ExpectAttackRepelled(int domain, const std::string& attack, double forged_value) {
  const std::string dir = crest::test::TempDir("attack_" + std::to_string(domain));
  // Tolerant of a starved host (the test is about what reaches the stage, not timing): the
  // attacker's own traffic takes CPU from the loop's five processes.
  ASSERT_GT(StartRealtimeRun(dir, domain, "emulator", 3.0, "", crest::test::TolerantRealtime(dir)),
            0)
      << Text(dir + "/out");
  const auto a =
      RunCommand("CREST_ATTACKER_DEADLINE_PERIODS=2000 " + std::string(CREST_TEST_ATTACKER) + " " +
                 std::to_string(domain) + " " + crest::test::RunPartition(dir) + " " + attack);
  ASSERT_EQ(a.exit_code, 0) << a.out;
  EXPECT_EQ(WaitForExitCode(dir), "1\n");
  const std::string out = Text(dir + "/out");
  EXPECT_NE(out.find("FAILED: samples were dropped or the stage tripped:"), std::string::npos)
      << out;
  EXPECT_NE(out.find("invalid_dropped"), std::string::npos) << out;
  auto periods = Csv(dir + "/emulator_record.csv");
  ASSERT_GE(periods.size(), 11999u);
  EXPECT_EQ(periods.back()[kSafe], "2");  // the stop, and no trip before it
  periods.pop_back();
  for (const auto& row : periods) {
    ASSERT_EQ(row[kSafe], "0") << row[kK];
    ASSERT_NE(std::stod(row[kCommand]), forged_value) << row[kK];
    ASSERT_LE(std::stoll(row[kCommandK]), std::stoll(row[kK])) << row[kK];
  }
  ExpectEveryCommandOnItsTick(periods, 2);
  std::cout << attack << ": " << a.out;
}

TEST(Attack, AForgedDriveCommandAtTheEndOfTheIndexRangeIsNeverApplied) {
  ExpectAttackRepelled(152, "drive_command 18446744073709551614 0.5 200", 0.5);
}

TEST(Attack, ADriveOf1e300FromAnotherParticipantNeverReachesTheStage) {
  ExpectAttackRepelled(153, "drive_command 100 1e300 200", 1e300);
}

TEST(Attack, AForgedEffortAtTheEndOfTheIndexRangeIsNeverApplied) {
  ExpectAttackRepelled(154, "control_effort 18446744073709551614 7.5 200", 7.5);
}

TEST(Attack, ASecondWriterOfDriveCommandsFollowingTheStageClockIsNeverApplied) {
  ExpectAttackRepelled(155, "follow 7.5 0.5", 7.5);
}

// Issue 35, finding 4: statuses "finished" for all five components ended a realtime run with
// exit 0 after 7497 of 16000 samples (7852 of 12000 here on the old main). A status counts only
// when sealed by the process its component is in (runtime/status_seal.hpp): the forged ones are
// dropped and counted, the run goes to its end, and it fails naming them (the record stays
// .partial, whole). (That a component is finished only with the run's samples behind it, and that
// counters never go down: runtime_test, MergeStatus.)
TEST(Attack, ForgedFinishedStatusesDoNotEndTheRun) {
  const std::string dir = crest::test::TempDir("attack_statuses");
  ASSERT_GT(StartRealtimeRun(dir, 194, "emulator", 3.0, "", crest::test::TolerantRealtime(dir)), 0)
      << Text(dir + "/out");
  const auto a = RunCommand(std::string(CREST_TEST_ATTACKER) + " 194 " +
                            crest::test::RunPartition(dir) + " status finished 1.0");
  ASSERT_EQ(a.exit_code, 0) << a.out;
  EXPECT_EQ(WaitForExitCode(dir), "1\n") << Text(dir + "/out");
  const std::string out = Text(dir + "/out");
  crest::test::ExpectForgedStatusesOfAllFiveNamed(out);
  EXPECT_EQ(Lines(dir + "/loop.csv.partial"), 12001u) << "the run went to its end";
  EXPECT_FALSE(fs::exists(dir + "/loop.csv"));
  std::cout << a.out;
}

TEST(Attack, AStrayWriterPresentAtTheStartIsRefusedOrNeverHeard) {
  const std::string dir = crest::test::TempDir("attack_first");
  // The run's partition known in advance (as if the attacker had seen it in an earlier discovery).
  const std::string run_id = "stray-writer-first-156";
  const std::string partition = "crest." + crest::runtime::RunTag(run_id);
  RunCommand("(" + std::string(CREST_TEST_ATTACKER) + " 156 " + partition + " follow 7.5 20 > " +
             dir + "/attacker.out 2>&1 &)");
  std::this_thread::sleep_for(500ms);
  const auto r = Crest("launch " + kDeploy + "/local-realtime.yaml --domain 156 --duration-s 1 " +
                       "--run-id " + run_id + " --timeout-s 5 --run-dir " + dir);
  RunCommand("pkill -f -- 'crest_test_attacke[r] 156 '");
  // Refused at start when discovery had found the stray writer by then; else its commands are
  // dropped from the first on (the gate already holds the actuator, proven by its link probe).
  // Either way the run is not ok and the stage never had the forged 7.5.
  EXPECT_EQ(r.exit_code, 1) << r.out;
  const bool refused =
      r.out.find("plant_emulator: topic drive_command has 2 writers on domain 156 partition " +
                 partition + ", the deployment has 1: another deployment (or a stray writer)") !=
      std::string::npos;
  const bool dropped = r.out.find("plant_emulator invalid_dropped") != std::string::npos;
  EXPECT_TRUE(refused || dropped) << r.out;
  for (const auto& row : Csv(dir + "/emulator_record.csv"))
    ASSERT_NE(std::stod(row[kCommand]), 7.5) << row[kK];
  std::cout << "a stray writer present at the start: " << (refused ? "refused" : "dropped") << "\n";
}

TEST(Attack, ASecondDeploymentOnTheSameDomainIsIsolatedAndNeverMerges) {
  // Two runs of one deploy file on one domain at once, each with its own (random) run id: neither
  // sees the other. Each run's loop record is exactly its own replay, so nothing of the other got
  // into it.
  const std::string a = crest::test::TempDir("second_deployment_a");
  const std::string b = crest::test::TempDir("second_deployment_b");
  // Both runs' watchdogs get half a second (the test is about isolation, not timing: ten
  // processes at 4 kHz on a 2-core host beside other tests tripped the second run's stage once).
  const std::string tolerant = crest::test::TolerantRealtime(a);
  ASSERT_GT(StartRealtimeRun(a, 157, "emulator", 3.0, "", tolerant), 0) << Text(a + "/out");
  const auto second = Crest("launch " + tolerant + " --domain 157 --duration-s 1 --record " + b +
                            "/loop.csv --run-dir " + b);
  EXPECT_EQ(second.exit_code, 0) << second.out;
  // The first: nothing foreign was ever heard (it may still have tripped, starved of CPU while the
  // second started: that is its supervisor's business, not a merge).
  WaitForExitCode(a);
  const std::string out = Text(a + "/out");
  for (const char* counter : {"invalid_dropped", "window_dropped", "bounds_dropped"})
    EXPECT_EQ(out.find(counter), std::string::npos) << out;
  for (const auto& [dir, seconds] : {std::pair{a, "3"}, std::pair{b, "1"}}) {
    const auto replay = Crest("simulate " + tolerant + " --duration-s " + seconds + " --replay " +
                              dir + " --record " + dir + "/replay.csv");
    ASSERT_EQ(replay.exit_code, 0) << replay.out;
    const std::string record =
        Text(dir + (fs::exists(dir + "/loop.csv") ? "/loop.csv" : "/loop.csv.partial"));
    ASSERT_GT(record.size(), 1000u) << dir;
    EXPECT_TRUE(Text(dir + "/replay.csv").substr(0, record.size()) == record) << dir;
  }
}

TEST(Replay, TheLabAcrossTwoNamespacesWithTheControllerFarAwayIsReplayedByteForByte) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "replay test did not run");
  const std::string dir = crest::test::TempDir("replay_two_hosts");
  const std::string lab = TwoHosts::RealtimeLab(dir);
  const std::string launch = std::string(CREST_EXECUTABLE) + " launch " + lab +
                             " --domain 107 --duration-s 1 --run-dir " + dir;
  const auto r = RunCommand(
      hosts.InStage(launch + "/stage --host stage --record " + dir + "/stage.csv") + " > " + dir +
      "/stage.out 2>&1 & " + hosts.InAnalysis(launch + "/analysis --host analysis") + " > " + dir +
      "/analysis.out 2>&1; a=$?; wait $!; s=$?; echo $s $a");
  ASSERT_EQ(r.out, "0 0\n") << Text(dir + "/stage.out") << Text(dir + "/analysis.out");
  // Both hosts were given one run id (CREST_RUN_ID): one partition, the id's tag.
  const auto run_tag = [](const std::string& out) {
    const size_t at = out.find(", run r");
    return at == std::string::npos ? std::string("none") : out.substr(at + 6, 16);
  };
  const std::string stage_out = Text(dir + "/stage.out");
  EXPECT_EQ(run_tag(stage_out), run_tag(Text(dir + "/analysis.out")));
  EXPECT_EQ(run_tag(stage_out).substr(0, 1), "r") << stage_out;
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

// Issue 35, finding 3: with only the stage host launched and the run id worked out from the layout,
// forged "running" statuses for the far host's components let the clock start, and an attacker's
// efforts drove the stage for 11990 of 12000 ticks, exit 0. Now a multi-host launch needs a run id
// given (a secret), the partition carries only its tag, and a status counts only when sealed by its
// component's process: the far host absent is a start-up failure naming what never came, and the
// stage never moves, whatever the attacker (who knows the partition) says.
TEST(Attack, TheFarHostAbsentIsAStartFailureWhateverStatusesAreForged) {
  const std::string dir = crest::test::TempDir("far_host_absent");
  // The realtime lab (the controller and the identifier on the far host), both hosts on loopback.
  const std::string lab =
      TwoHosts::RealtimeLab(dir, {{"192.168.10.10", "127.0.0.1"}, {"192.168.10.20", "127.0.0.1"}});
  const std::string launch = std::string(CREST_EXECUTABLE) + " launch " + lab +
                             " --host stage --domain 177 --duration-s 3 --timeout-s 6 --run-dir " +
                             dir;
  const auto unnamed = RunCommand("env -u CREST_RUN_ID " + launch + " 2>&1");
  EXPECT_EQ(unnamed.exit_code, 2) << unnamed.out;
  EXPECT_NE(unnamed.out.find("a deployment on 2 hosts needs the same run id on every host, a "
                             "secret: export CREST_RUN_ID=$(crest run-id)"),
            std::string::npos)
      << unnamed.out;
  EXPECT_FALSE(fs::exists(dir + "/launch.json")) << "nothing started";

  const std::string run_id = "far-host-absent-177-secret";
  const std::string partition = "crest." + crest::runtime::RunTag(run_id);
  RunCommand("(CREST_RUN_ID=" + run_id + " " + launch + " > " + dir + "/out 2>&1; echo $? > " +
             dir + "/rc) > /dev/null 2>&1 &");
  const auto a =
      RunCommand(std::string(CREST_TEST_ATTACKER) + " 177 " + partition + " status running 5");
  ASSERT_EQ(a.exit_code, 0) << a.out;
  EXPECT_EQ(WaitForExitCode(dir), "1\n") << Text(dir + "/out");
  const std::string out = Text(dir + "/out");
  EXPECT_NE(out.find("FAILED: no progress for 6 s (recorded 0 of 12000 samples); the clock never "
                     "started: never heard from its own process: reset_controller (process "
                     "controller on host analysis), frequency_identifier (process identifier on "
                     "host analysis); not running: plant_emulator ("),
            std::string::npos)
      << out;
  // The forged statuses were heard, and dropped, by the stage's processes.
  EXPECT_NE(out.find("component statuses not sealed by the process they name were dropped"),
            std::string::npos)
      << out;
  EXPECT_EQ(out.find("starting the clock"), std::string::npos) << out;
  for (const char* record : {"/emulator_record.csv", "/emulator_record.csv.partial"})
    EXPECT_LE(Lines(dir + record), 1u) << record << ": the stage moved";
  std::cout << "far host absent, forged statuses: " << a.out;
}

}  // namespace

namespace {

using crest::test::ClockedStage;

TEST(ClockedDac, GetsCommandKAtTickKPlusDAndTheRunIsReplayedByteForByte) {
  const std::string dir = crest::test::TempDir("clocked_dac");
  const std::string deploy = ClockedStage(dir);
  const auto run = Crest("launch " + deploy + " --domain 158 --duration-s 1 --record " + dir +
                         "/loop.csv --run-dir " + dir);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_FALSE(fs::exists(dir + "/emulator_record.csv"));
  const auto ticks = Csv(dir + "/dac_record.csv");
  EXPECT_EQ(ticks.size(), 3999u);  // ticks 0 -> 1 up to 3998 -> 3999
  const size_t misses = ExpectEveryCommandOnItsTick(ticks, 2);
  // crest simulate of the same loop with the emulator, given the DAC's ticks, is this run.
  ExpectTheReplayIsTheRun(dir);
  std::cout << "a DAC on the stage clock: " << ticks.size() << " ticks, " << misses
            << " deadline misses, replayed byte for byte\n";
}

TEST(ClockedDac, InLockstepIsRefusedNamingTheFileAndTheMode) {
  const std::string dir = crest::test::TempDir("clocked_dac_lockstep");
  const auto r = Crest("launch " + ClockedStage(dir, {{"mode: realtime", "mode: lockstep"}}) +
                       " --domain 158 --duration-s 0.1 --run-dir " + dir);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(dir + "/dac.yaml: device test_clocked_dac is a DAC on the stage's sample "
                             "clock: it needs mode: realtime"),
            std::string::npos)
      << r.out;
}

TEST(ClockedDac, AStalledControllerLatchesItsSafeValueOnTheStageClock) {
  const std::string dir = crest::test::TempDir("clocked_dac_sigstop");
  const auto run = RunWithTheControllerStalled(dir, 159, ClockedStage(dir));
  EXPECT_EQ(run.exit_code, "1\n") << run.out;
  EXPECT_NE(run.out.find("DAC watchdog: no drive command for its tick 800 ticks in a row"),
            std::string::npos)
      << run.out;
  // The run stopped before its clock served every tick: the record is not whole, and says so.
  EXPECT_FALSE(fs::exists(dir + "/dac_record.csv"));
  const auto ticks = Csv(dir + "/dac_record.csv.partial");
  const size_t misses = ExpectEveryCommandOnItsTick(ticks, 2);
  EXPECT_GE(misses, 799u);
  const size_t safe_at = FirstSafeTick(ticks);
  ASSERT_GT(safe_at, 0u);
  // Latched: every later tick puts out the safe value (the stop's rows, 2, at the very end).
  for (size_t i = safe_at; i < ticks.size(); ++i) {
    ASSERT_NE(ticks[i][kSafe], "0") << i;
    ASSERT_EQ(std::stod(ticks[i][kCommand]), 0.0) << i;
  }
  std::cout << "a DAC on the stage clock, its controller stopped: " << misses
            << " misses, safe from tick " << safe_at << " of " << ticks.size() << "\n";
}

}  // namespace
