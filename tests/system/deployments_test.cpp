// The deployments besides deploy/local.yaml: in wall-clock time (local-realtime.yaml, five
// processes at 4 kHz), composed (composed.yaml) and on two hosts (lab-two-hosts.yaml). A normal
// realtime run's counters; kill -9 of the controller mid-run (the actuator's watchdog drives the
// safe value, measured from the emulator's record; the launcher names the dead process and exits
// non-zero; the record up to the kill is intact); a composed process in lockstep recording exactly
// what separate processes record; the lab file across two network namespaces this test makes,
// recording exactly what one host records. Domains 76 to 79 and 100 to 105.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

using crest::test::Crest;
using crest::test::Csv;
using crest::test::kDeploy;
using crest::test::Lines;
using crest::test::RunCommand;
using crest::test::StartRealtimeRunAndFindTheController;
using crest::test::Text;
using crest::test::TwoHosts;
using crest::test::Variant;
using crest::test::WaitForExitCode;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

TEST(Realtime, FiveProcessesRunInWallClockTimeAndCountWhatWasLate) {
  const std::string dir = crest::test::TempDir("realtime_normal");
  const auto r = crest::test::CrestSplit(
      "launch " + kDeploy + "/local-realtime.yaml --domain 76 --duration-s 0.5 --json --record " +
      dir + "/loop.csv --run-dir " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["mode"], "realtime");
  EXPECT_EQ(j["recorded"].get<uint64_t>(), 2000u);
  // 2000 periods at 4 kHz took about half a second of wall time (lockstep would take a fraction).
  EXPECT_GT(j["run_s"].get<double>(), 0.4) << j.dump(2);
  const auto& emulator = j["components"]["plant_emulator"];
  ASSERT_TRUE(emulator.is_object()) << j.dump(2);
  EXPECT_LE(emulator["late"].get<uint64_t>(), emulator["samples"].get<uint64_t>());
  // The emulator's record: one row per tick. Tick k applies the command computed from sample
  // k - D (D = 2 in local-realtime.yaml) and no other: never an earlier one, never an older one
  // once a newer was applied; a tick whose command had not come holds the value before (a miss).
  auto periods = Csv(dir + "/emulator_record.csv");
  ASSERT_GE(periods.size(), 2000u);
  // The last row: the stage left at its safe drive when the run stopped.
  EXPECT_EQ(periods.back()[4], "2");
  EXPECT_EQ(periods.back()[2], "0");
  periods.pop_back();
  size_t misses = 0;
  for (size_t i = 0; i < periods.size(); ++i) {
    ASSERT_EQ(periods[i].size(), 6u) << i;
    EXPECT_EQ(std::stoull(periods[i][0]), i);
    const long long command_k = std::stoll(periods[i][3]);
    EXPECT_EQ(periods[i][4], "0") << i;  // no watchdog trip in a healthy run
    if (i < 2) {
      EXPECT_EQ(command_k, -1) << i;  // nothing computed for the first D ticks
    } else if (periods[i][5] == "1") {
      ++misses;
      EXPECT_LT(command_k, static_cast<long long>(i) - 2) << i;  // the value before, held
      EXPECT_EQ(periods[i][2], periods[i - 1][2]) << i;
    } else {
      EXPECT_EQ(command_k, static_cast<long long>(i) - 2) << i;
    }
  }
  EXPECT_EQ(misses, emulator["late"].get<uint64_t>());
  EXPECT_LT(misses, periods.size() / 20) << "more than 5 % of the ticks missed their command";
  std::cout << "latency budget 2 samples at 4 kHz: " << misses << " of " << periods.size()
            << " ticks missed their command\n";
}

TEST(Realtime, KillingTheControllerLatchesTheStageSafeAfterDeadlinePeriodsMisses) {
  const std::string dir = crest::test::TempDir("realtime_kill");
  // 30 s at most; the controller is killed after about a second.
  const pid_t controller = StartRealtimeRunAndFindTheController(dir, 77);
  ASSERT_GT(controller, 0) << Text(dir + "/out");
  ASSERT_EQ(kill(controller, SIGKILL), 0);
  EXPECT_EQ(WaitForExitCode(dir), "1\n");
  const std::string out = Text(dir + "/out");
  EXPECT_NE(out.find("process controller died before the run finished (killed by signal 9"),
            std::string::npos)
      << out;

  // The loop record up to the kill, left as loop.csv.partial (the run failed): whole rows, every
  // sample from 0 in order.
  EXPECT_FALSE(fs::exists(dir + "/loop.csv"));
  const auto record = Csv(dir + "/loop.csv.partial");
  ASSERT_GE(record.size(), 4000u);
  for (size_t i = 0; i < record.size(); ++i) {
    ASSERT_EQ(record[i].size(), 8u) << i;
    ASSERT_EQ(std::stoull(record[i][0]), i);
  }
  // The emulator's record: the last controller command, then deadline_periods (800) ticks without
  // their command: the stage's own watchdog latches the safe drive at the 800th; 0 from then on
  // (before the actuator's watchdog, 1000 periods, would have).
  const auto periods = Csv(dir + "/emulator_record.csv");
  int64_t last_command_k = -1;
  size_t last_command_at = 0, safe_at = 0;
  for (size_t i = 0; i < periods.size(); ++i) {
    const std::string& safe = periods[i][4];
    if (safe == "0" && std::stoll(periods[i][3]) > last_command_k)
      last_command_k = std::stoll(periods[i][3]), last_command_at = i;
    if (safe != "0") {
      EXPECT_EQ(safe, "1")
          << "the first safe value came from the shutdown, not the watchdog, at period " << i;
      safe_at = i;
      break;
    }
  }
  ASSERT_GT(safe_at, 0u) << "no safe value in the emulator's record";
  const size_t silence = safe_at - last_command_at;
  std::cout << "stage watchdog: safe drive " << silence
            << " ticks after the last command (deadline_periods 800)\n";
  EXPECT_EQ(silence, 800u);
  for (size_t i = last_command_at + 1; i < safe_at; ++i) ASSERT_EQ(periods[i][5], "1") << i;
  for (size_t i = safe_at; i < periods.size(); ++i) {
    ASSERT_EQ(std::stod(periods[i][2]), 0.0) << i;
    ASSERT_NE(periods[i][4], "0") << i;
  }
  EXPECT_NE(out.find("stage watchdog: no drive command for its tick 800 ticks in a row"),
            std::string::npos)
      << out;
}

TEST(Realtime, AStalledControllerTripsTheWatchdogAndTheSafeValueStaysLatched) {
  const std::string dir = crest::test::TempDir("realtime_sigstop");
  // 0.5 s stalled (2000 periods at 4 kHz, twice the watchdog's 1000), then it works off its
  // backlog: before, the actuator applied those stale commands and the loop ran on.
  const auto run = crest::test::RunWithTheControllerStalled(dir, 142);
  EXPECT_EQ(run.exit_code, "1\n") << run.out;
  const std::string& out = run.out;
  EXPECT_NE(out.find("watchdog: no command for 250 ms after sample"), std::string::npos) << out;
  EXPECT_NE(out.find("the safe value is latched until the run ends"), std::string::npos) << out;
  // The launcher names the trip, in the stage's words, not a process that "died".
  EXPECT_NE(out.find("process emulator stopped before the run finished (exit status 1): "
                     "plant_emulator failed: stage watchdog: no drive command for its tick"),
            std::string::npos)
      << out;
  EXPECT_EQ(out.find("died before the run finished"), std::string::npos) << out;
  // The emulator's record: once the safe value came, every later period has it.
  const auto periods = Csv(dir + "/emulator_record.csv");
  const size_t safe_at = crest::test::FirstSafeTick(periods);
  ASSERT_GT(safe_at, 0u) << "no safe value in the emulator's record";
  for (size_t i = safe_at; i < periods.size(); ++i) {
    ASSERT_NE(periods[i][4], "0") << "period " << i << " applied a command after the trip at "
                                  << safe_at;
    ASSERT_EQ(std::stod(periods[i][2]), 0.0) << i;
  }
  std::cout << "watchdog: safe from period " << safe_at << " to the end ("
            << periods.size() - safe_at << " periods)\n";
}

TEST(Realtime, AComposedProcessInLockstepRecordsExactlyWhatSeparateProcessesRecord) {
  const std::string dir = crest::test::TempDir("realtime_composed");
  const std::string composed =
      Variant("composed.yaml", dir + "/composed.yaml", {{"mode: realtime", "mode: lockstep"}});
  const std::string separate =
      Variant("composed.yaml", dir + "/separate.yaml",
              {{"mode: realtime", "mode: lockstep"},
               {"      loop:       { bus: cyclonedds, components: [encoder_acquisition, "
                "reset_controller, actuator_output] }",
                "      encoder:    { bus: cyclonedds, components: [encoder_acquisition] }\n"
                "      controller: { bus: fastdds, components: [reset_controller] }\n"
                "      actuator:   { bus: cyclonedds, components: [actuator_output] }"}});
  ASSERT_NE(composed, separate);
  // Each run in a folder of its own: a folder holds one run (launch.json claims it).
  const auto a = Crest("launch " + composed + " --domain 78 --duration-s 0.3 --record " + dir +
                       "/composed.csv --run-dir " + dir + "/composed");
  ASSERT_EQ(a.exit_code, 0) << a.out;
  const auto b = Crest("launch " + separate + " --domain 79 --duration-s 0.3 --record " + dir +
                       "/separate.csv --run-dir " + dir + "/separate");
  ASSERT_EQ(b.exit_code, 0) << b.out;
  EXPECT_EQ(Lines(dir + "/composed.csv"), 6001u);
  EXPECT_EQ(Text(dir + "/composed.csv"), Text(dir + "/separate.csv"));
}

// Issue 35, finding 6: on a full disk a realtime run ended "8000 of 8000", exit 0, with
// emulator_record.csv cut mid-row (then simulate --replay failed). The stage record is written
// under .partial and takes its name only when every tick's row was written: a write error fails
// the run (exit 1) naming the file, which stays .partial. (/dev/full stands for the full disk:
// every write to it fails with ENOSPC.)
TEST(Records, AStageRecordThatCannotBeWrittenWholeFailsTheRunAndKeepsItsPartialName) {
  const std::string dir = crest::test::TempDir("record_full");
  std::filesystem::create_symlink("/dev/full", dir + "/emulator_record.csv.partial");
  const auto r = Crest("launch " + crest::test::TolerantRealtime(dir) +
                       " --domain 191 --duration-s 1 --run-dir " + dir);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find(dir + "/emulator_record.csv.partial: the stage record could not be written "
                             "(No space left on device): it is kept as it is, not whole"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("FAILED: process emulator ended with exit status 1"), std::string::npos)
      << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/emulator_record.csv"));
  // Written whole, it takes its name: the header, a row per tick and the stop's (4000 samples at
  // 4 kHz: ticks 0 to 3998, and the stop at 3999).
  const std::string good = crest::test::TempDir("record_whole");
  const auto ok = Crest("launch " + crest::test::TolerantRealtime(good) +
                        " --domain 191 --duration-s 1 --run-dir " + good);
  ASSERT_EQ(ok.exit_code, 0) << ok.out;
  EXPECT_FALSE(std::filesystem::exists(good + "/emulator_record.csv.partial"));
  EXPECT_EQ(Lines(good + "/emulator_record.csv"), 1u + 4000u);
  EXPECT_EQ(Csv(good + "/emulator_record.csv").back()[4], "2") << "the last row is the stop";
}

// Finding 6 too: crest launch never wrote launch.json, so a second launch into the same --run-dir
// replaced emulator_record.csv (4001 rows by 801) with exit 0. The folder is claimed at the start
// (launch.json, created exclusively) and the second launch is refused before anything starts; the
// first runs on to its whole record.
TEST(Records, ASecondLaunchIntoAFolderARunIsUsingIsRefusedAndTheFirstRunIsKept) {
  const std::string dir = crest::test::TempDir("record_claimed");
  ASSERT_GT(crest::test::StartRealtimeRun(dir, 192, "emulator", 3.0, "",
                                          crest::test::TolerantRealtime(dir)),
            0)
      << Text(dir + "/out");
  EXPECT_NE(Text(dir + "/launch.json").find("\"state\": \"running\""), std::string::npos);
  const auto second = Crest("launch " + kDeploy +
                            "/local-realtime.yaml --domain 193 --duration-s "
                            "0.2 --run-dir " +
                            dir);
  EXPECT_EQ(second.exit_code, 2) << second.out;
  EXPECT_NE(second.out.find("--run-dir " + dir + " holds an earlier run (launch.json)"),
            std::string::npos)
      << second.out;
  EXPECT_EQ(second.out.find("configured"), std::string::npos) << "a process started";
  EXPECT_EQ(WaitForExitCode(dir), "0\n") << Text(dir + "/out");
  EXPECT_EQ(Lines(dir + "/emulator_record.csv"), 1u + 12000u);
  const auto summary = nlohmann::json::parse(Text(dir + "/launch.json"), nullptr, false);
  ASSERT_TRUE(summary.is_object());
  EXPECT_EQ(summary["ok"], true) << "the run's summary replaced the start's marker";
}

TEST(TwoHosts, TheLabFileAcrossTwoNetworkNamespacesRecordsWhatOneHostRecords) {
  const TwoHosts hosts;
  if (!hosts.ok())
    GTEST_SKIP() << "cannot create network namespaces here (needs root and iproute2): the two-host "
                    "test did not run";
  const std::string dir = crest::test::TempDir("two_hosts");
  const std::string lab = Variant("lab-two-hosts.yaml", dir + "/lab.yaml", TwoHosts::Addresses());
  const std::string launch = std::string(CREST_EXECUTABLE) + " launch " + lab +
                             " --domain 100 --duration-s 0.3 --run-dir " + dir;
  const auto r = RunCommand(
      hosts.InStage(launch + "/stage --host stage --record " + dir + "/stage.csv") + " > " + dir +
      "/stage.out 2>&1 & " + hosts.InAnalysis(launch + "/analysis --host analysis --json") + " > " +
      dir + "/analysis.json 2> " + dir + "/analysis.out; a=$?; wait $!; s=$?; echo $s $a");
  EXPECT_EQ(r.out, "0 0\n") << Text(dir + "/stage.out") << Text(dir + "/analysis.out");
  // The analysis host's launcher and identifier got every sample over the link; the stage's record
  // is crest simulate's (one host, one process) to the bit.
  const auto analysis = nlohmann::json::parse(Text(dir + "/analysis.json"), nullptr, false);
  ASSERT_TRUE(analysis.is_object()) << Text(dir + "/analysis.out");
  EXPECT_EQ(analysis["recorded"].get<uint64_t>(), 6000u);
  EXPECT_GE(analysis["components"]["frequency_identifier"]["samples"].get<uint64_t>(), 5999u)
      << analysis.dump(2);
  EXPECT_EQ(analysis["components"]["frequency_identifier"]["sequence_gaps"].get<uint64_t>(), 0u);
  const auto sim = Crest("simulate " + lab + " --duration-s 0.3 --record " + dir + "/simulate.csv");
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  EXPECT_EQ(Lines(dir + "/stage.csv"), 6001u);
  EXPECT_EQ(Text(dir + "/stage.csv"), Text(dir + "/simulate.csv"));
}

// Both hosts of lab (launched with extra, into dir) under way, then the link cut once the stage has
// recorded 4000 samples: the seconds from the cut until each host's launcher ended (stage,
// analysis; -1 when one did not end within 40 s). Each host's stdout in dir/<host>.json, stderr in
// dir/<host>.out, exit code in dir/<host>.rc.
std::pair<double, double> CutTheLinkUnderWay(const TwoHosts& hosts, const std::string& lab,
                                             const std::string& dir, const std::string& extra) {
  const std::string launch =
      std::string(CREST_EXECUTABLE) + " launch " + lab + extra + " --json --run-dir " + dir;
  RunCommand("(" + hosts.InStage(launch + "/stage --host stage --record " + dir + "/stage.csv") +
             " > " + dir + "/stage.json 2> " + dir + "/stage.out; echo $? > " + dir +
             "/stage.rc) > /dev/null 2>&1 & (" +
             hosts.InAnalysis(launch + "/analysis --host analysis") + " > " + dir +
             "/analysis.json 2> " + dir + "/analysis.out; echo $? > " + dir +
             "/analysis.rc) > /dev/null 2>&1 &");
  const auto until = std::chrono::steady_clock::now() + 30s;
  // Written to stage.csv.partial until the run is whole (this one is cut: it stays partial).
  while (Lines(dir + "/stage.csv.partial") < 4000 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(20ms);
  EXPECT_GE(Lines(dir + "/stage.csv.partial"), 4000u)
      << Text(dir + "/stage.out") << Text(dir + "/analysis.out");
  EXPECT_TRUE(hosts.Cut());
  const auto cut = std::chrono::steady_clock::now();
  double stage_s = -1.0, analysis_s = -1.0;
  while ((stage_s < 0.0 || analysis_s < 0.0) && std::chrono::steady_clock::now() < cut + 40s) {
    const double since =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - cut).count();
    if (stage_s < 0.0 && fs::exists(dir + "/stage.rc")) stage_s = since;
    if (analysis_s < 0.0 && fs::exists(dir + "/analysis.rc")) analysis_s = since;
    std::this_thread::sleep_for(20ms);
  }
  std::this_thread::sleep_for(50ms);
  return {stage_s, analysis_s};
}

TEST(TwoHosts, CuttingTheLinkUnderARemoteControllerIsDetectedAndTheActuatorGoesSafe) {
  const TwoHosts hosts;
  if (!hosts.ok())
    GTEST_SKIP() << "cannot create network namespaces here (needs root and iproute2): the link "
                    "test did not run";
  const std::string dir = crest::test::TempDir("two_hosts_cut");
  // The lab file in realtime at 4 kHz with the controller on the analysis host: the loop crosses
  // the link. A launcher's own timeout (10 s) is not what ends it.
  const auto [stage_s, analysis_s] = CutTheLinkUnderWay(
      hosts, TwoHosts::RealtimeLab(dir), dir, " --domain 101 --duration-s 30 --timeout-s 10");
  // The stage notices first: deadline_periods (100) ticks without their command latch its safe
  // drive and the emulator fails, naming its watchdog; the stage's launcher exits non-zero; the
  // actuator's reader saw its deadline pass (the cut was detected on the stage host).
  EXPECT_EQ(Text(dir + "/stage.rc"), "1\n") << Text(dir + "/stage.out");
  const auto stage = nlohmann::json::parse(Text(dir + "/stage.json"), nullptr, false);
  ASSERT_TRUE(stage.is_object()) << Text(dir + "/stage.out");
  EXPECT_NE(stage["components"]["plant_emulator"]["last_error"].get<std::string>().find(
                "stage watchdog: no drive command for its tick 100 ticks in a row"),
            std::string::npos)
      << stage.dump(2);
  EXPECT_GT(stage["components"]["actuator_output"]["missed_deadlines"].get<uint64_t>(), 0u)
      << stage.dump(2);
  // The emulator's record: the stage's safe drive exactly 100 ticks after the last command that
  // crossed the link.
  const auto periods = Csv(dir + "/stage/emulator_record.csv");
  int64_t last_command_k = -1;
  size_t last_command_at = 0, safe_at = 0;
  for (size_t i = 0; i < periods.size() && safe_at == 0; ++i) {
    if (periods[i][4] == "0" && std::stoll(periods[i][3]) > last_command_k)
      last_command_k = std::stoll(periods[i][3]), last_command_at = i;
    if (periods[i][4] != "0") safe_at = i;
  }
  ASSERT_GT(safe_at, 0u) << "no safe value in the emulator's record";
  EXPECT_EQ(periods[safe_at][4], "1");  // the watchdog's, not the shutdown's
  EXPECT_EQ(safe_at - last_command_at, 100u);
  // The far host finds the stage host lost within the lease (issue 37, item 1: it waited for its
  // 20 s timeout before) and exits 1, naming it.
  EXPECT_EQ(Text(dir + "/analysis.rc"), "1\n") << Text(dir + "/analysis.out");
  EXPECT_NE(Text(dir + "/analysis.out").find("host stage lost: no status from process "),
            std::string::npos)
      << Text(dir + "/analysis.out");
  std::cout << "realtime, link cut: the stage host ended " << stage_s << " s after, the far host "
            << analysis_s << " s after\n";
}

// Issue 37, item 1: with the link down in lockstep both hosts stalled and exited 1 only when
// --timeout-s ran out, the far processes 0, with no safe latch. Each host now watches the other's
// processes by their statuses: a host silent for the lease (1 s) fails every running component on
// the other, naming the host and what it runs; the stage stops at its safe value, both exit 1, and
// the stage's record stays .partial.
TEST(TwoHosts, CuttingTheLinkInLockstepFailsBothHostsWithinTheLeaseNamingTheOther) {
  const TwoHosts hosts;
  if (!hosts.ok())
    GTEST_SKIP() << "cannot create network namespaces here (needs root and iproute2): the link "
                    "test did not run";
  const std::string dir = crest::test::TempDir("two_hosts_cut_lockstep");
  const std::string lab = Variant("lab-two-hosts.yaml", dir + "/lab.yaml", TwoHosts::Addresses());
  const auto [stage_s, analysis_s] =
      CutTheLinkUnderWay(hosts, lab, dir, " --domain 108 --duration-s 30 --timeout-s 30");
  const std::string stage = Text(dir + "/stage.out"), analysis = Text(dir + "/analysis.out");
  EXPECT_EQ(Text(dir + "/stage.rc"), "1\n") << stage;
  EXPECT_EQ(Text(dir + "/analysis.rc"), "1\n") << analysis;
  EXPECT_NE(stage.find("host analysis lost: no status from process identifier "
                       "(frequency_identifier) for "),
            std::string::npos)
      << stage;
  // (Those of its processes past the lease when it is first found: the last status of each came
  // at its own moment.)
  EXPECT_NE(analysis.find("host stage lost: no status from process "), std::string::npos)
      << analysis;
  for (const std::string& out : {stage, analysis})
    EXPECT_EQ(out.find("no progress for"), std::string::npos) << out;
  // The actuator failed on the loss (its SafeStop drove the safe value), and the loop record is
  // not whole.
  const auto summary = nlohmann::json::parse(Text(dir + "/stage.json"), nullptr, false);
  ASSERT_TRUE(summary.is_object()) << stage;
  EXPECT_NE(summary["components"]["actuator_output"]["last_error"].get<std::string>().find(
                "host analysis lost"),
            std::string::npos)
      << summary.dump(2);
  EXPECT_FALSE(fs::exists(dir + "/stage.csv"));
  EXPECT_TRUE(fs::exists(dir + "/stage.csv.partial"));
  std::cout << "lockstep, link cut: the stage host ended " << stage_s << " s after, the far host "
            << analysis_s << " s after (the lease is 1 s; --timeout-s 30)\n";
}

// The ports deploy/README.md documents for a firewall (issue 37, item 5): every UDP socket of a
// run's processes and its launcher, on either vendor, is one of the domain's well-known RTPS ports
// (B + 10 to B + 75, B = 7400 + 250 domain_id) or a sender's ephemeral port (the kernel's local
// port range, which nothing sends to), and each process listens on at least one of the former.
TEST(Ports, EveryProcessListensOnlyOnTheDomainsDocumentedPorts) {
  for (const auto& [bus, domain] : {std::pair{"cyclonedds", 31}, std::pair{"fastdds", 32}}) {
    SCOPED_TRACE(bus);
    const std::string dir = crest::test::TempDir(std::string("ports_") + bus);
    RunCommand("(" CREST_EXECUTABLE " launch " + kDeploy + "/local.yaml --bus " + bus +
               " --domain " + std::to_string(domain) + " --duration-s 3 --record " + dir +
               "/loop.csv --run-dir " + dir + " > " + dir + "/out 2>&1; echo $? > " + dir +
               "/rc) > /dev/null 2>&1 &");
    const auto until = std::chrono::steady_clock::now() + 30s;
    while (Lines(dir + "/loop.csv.partial") < 4000 && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(20ms);
    ASSERT_GE(Lines(dir + "/loop.csv.partial"), 4000u) << Text(dir + "/out");
    const auto pids = RunCommand("for p in $(pgrep -f -- '--domai[n] " + std::to_string(domain) +
                                 " '); do [ \"$(cat /proc/$p/comm)\" = crest ] && echo $p; done");
    const auto sockets = RunCommand("ss -H -uanp");
    const int base = 7400 + 250 * domain;
    std::map<std::string, int> in_range;  // pid -> its sockets on the domain's ports
    std::istringstream pid_list(pids.out);
    for (std::string pid; pid_list >> pid;) in_range[pid] = 0;
    ASSERT_EQ(in_range.size(), 6u) << "five processes and the launcher: " << pids.out;
    std::istringstream lines(sockets.out);
    for (std::string line; std::getline(lines, line);) {
      std::vector<std::string> owners;  // a socket may be shared (inherited across a fork)
      for (const auto& [p, count] : in_range)
        if (line.find("pid=" + p + ",") != std::string::npos) owners.push_back(p);
      if (owners.empty()) continue;
      EXPECT_EQ(owners.size(), 1u) << "a socket shared between processes: " << line;
      std::istringstream fields(line);
      std::string state, recv_q, send_q, local;
      fields >> state >> recv_q >> send_q >> local;
      const int port = std::stoi(local.substr(local.rfind(':') + 1));
      const bool documented = port >= base + 10 && port <= base + 75;
      EXPECT_TRUE(documented || port >= 32768) << "port " << port << ": " << line;
      for (const std::string& p : owners) in_range[p] += documented ? 1 : 0;
    }
    for (const auto& [pid, count] : in_range) EXPECT_GE(count, 1) << "pid " << pid;
    EXPECT_EQ(WaitForExitCode(dir), "0\n") << Text(dir + "/out");
  }
}

TEST(Systemd, TheUnitTemplateRunsEveryProcessOfADeploymentWithoutALauncher) {
  // deploy/systemd/crest@.service's ExecStart, with the environment file's variables and %i filled
  // in, for each process of deploy/local.yaml: the five start, find each other and finish.
  const std::string unit = Text(kDeploy + "/systemd/crest@.service");
  const size_t at = unit.find("\nExecStart=");
  ASSERT_NE(at, std::string::npos);
  const std::string exec = unit.substr(at + 11, unit.find('\n', at + 1) - at - 11);
  const std::string dir = crest::test::TempDir("systemd");
  std::string script = "pids=''; ";
  for (const std::string process :
       {"emulator", "encoder", "controller", "actuator", "identifier"}) {
    std::string command = exec;
    for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
             {"/usr/local/bin/crest", CREST_EXECUTABLE},
             {"${CREST_DEPLOY}", kDeploy + "/local.yaml"},
             {"${CREST_DOMAIN}", "102"},
             {"${CREST_RUN_DIR}", dir},
             {"%i", process}})
      for (size_t i; (i = command.find(from)) != std::string::npos;)
        command.replace(i, from.size(), to);
    script += command + " > " + dir + "/" + process + ".log 2>&1 & pids=\"$pids $!\"; ";
  }
  script += "rc=0; for p in $pids; do wait $p || rc=1; done; echo $rc";
  const auto r = RunCommand(script);
  EXPECT_EQ(r.out, "0\n") << Text(dir + "/controller.log") << Text(dir + "/emulator.log");
  EXPECT_NE(Text(dir + "/controller.log").find("reset_controller: 24000 samples, 0 sequence gaps"),
            std::string::npos)
      << Text(dir + "/controller.log");
  EXPECT_TRUE(fs::exists(dir + "/identifier/identifier_raw.csv"));
}

TEST(ComponentExecutables, EachRunsItsProcessOfADeploymentLinkedWithItsOwnComponentOnly) {
  // The five crest-<component> executables, one per process of deploy/local.yaml, no launcher: they
  // find each other, run the 1.2 s and exit 0 (as the systemd units of a lab would run them).
  const std::string dir = crest::test::TempDir("component_executables");
  const std::vector<std::string> kinds{"plant_emulator", "encoder_acquisition", "reset_controller",
                                       "actuator_output", "frequency_identifier"};
  auto exe = [](std::string kind) {
    std::replace(kind.begin(), kind.end(), '_', '-');
    return std::string(CREST_BINARY_DIR) + "/components/crest-" + kind;
  };
  std::string script = "pids=''; ";
  for (const std::string& kind : kinds)
    script += exe(kind) + " " + kDeploy +
              "/local.yaml --domain 106 --exit-when-finished --run-dir " + dir + " > " + dir + "/" +
              kind + ".log 2>&1 & pids=\"$pids $!\"; ";
  script += "rc=0; for p in $pids; do wait $p || rc=1; done; echo $rc";
  const auto r = RunCommand(script);
  EXPECT_EQ(r.out, "0\n") << Text(dir + "/reset_controller.log")
                          << Text(dir + "/plant_emulator.log");
  EXPECT_NE(
      Text(dir + "/reset_controller.log").find("reset_controller: 24000 samples, 0 sequence gaps"),
      std::string::npos)
      << Text(dir + "/reset_controller.log");
  // Each executable holds its own component's class and none of the other four.
  const std::map<std::string, std::string> classes{{"plant_emulator", "PlantEmulator"},
                                                   {"encoder_acquisition", "EncoderAcquisition"},
                                                   {"reset_controller", "ResetController"},
                                                   {"actuator_output", "ActuatorOutput"},
                                                   {"frequency_identifier", "FrequencyIdentifier"}};
  for (const std::string& kind : kinds) {
    for (const auto& [other, name] : classes) {
      const auto n = RunCommand("nm -C " + exe(kind) + " | grep -c 'crest::components::" + name +
                                "::' || true");
      if (other == kind) {
        EXPECT_NE(n.out, "0\n") << exe(kind) << " lacks " << name;
      } else {
        EXPECT_EQ(n.out, "0\n") << exe(kind) << " links " << name;
      }
    }
  }
  // A process that hosts more than the executable's own component is refused, naming both.
  const auto composed =
      RunCommand(exe("reset_controller") + " " + kDeploy + "/composed.yaml 2>&1; echo rc=$?");
  EXPECT_NE(composed.out.find("rc=2"), std::string::npos) << composed.out;
  EXPECT_NE(composed.out.find("besides reset_controller"), std::string::npos) << composed.out;
}

TEST(Monitor, ShowsEveryComponentOfARunningDeployment) {
  const std::string dir = crest::test::TempDir("monitor");
  RunCommand(
      "(" CREST_EXECUTABLE " launch " + kDeploy +
      "/local-realtime.yaml --domain 103 --run-id monitored-run-0103 --duration-s 3 --run-dir " +
      dir + " > " + dir + "/launch.out 2>&1; echo $? > " + dir + "/rc) > /dev/null 2>&1 &");
  const auto m = crest::test::CrestSplit(
      "monitor " + kDeploy +
      "/local-realtime.yaml --domain 103 --run-id monitored-run-0103 --duration-s 2 --json");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const auto j = nlohmann::json::parse(m.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << m.out;
  for (const char* c : {"plant_emulator", "encoder_acquisition", "reset_controller",
                        "actuator_output", "frequency_identifier"}) {
    ASSERT_TRUE(j.contains(c)) << c << ": " << j.dump(2);
    EXPECT_GT(j[c]["samples"].get<uint64_t>(), 0u) << c;
    // The identifier's plan (params/realtime/frequency_identifier.yaml) ends 1.73 s into the run:
    // on a quick start it is done before the monitor's 2 s are.
    if (std::string(c) == "frequency_identifier" && j[c]["state"] == "finished") continue;
    EXPECT_EQ(j[c]["state"], "running") << c;
  }
  EXPECT_GT(j["plant_emulator"]["rate_hz"].get<double>(),
            2000.0);  // 4 kHz, give or take a status period
  // The table, as a terminal would show it.
  const auto t = Crest("monitor " + kDeploy +
                       "/local-realtime.yaml --domain 103 --run-id monitored-run-0103 --duration-s "
                       "0.6 --interval-s 0.5");
  EXPECT_NE(t.out.find("reset_controller"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("step us"), std::string::npos) << t.out;
  const auto until = std::chrono::steady_clock::now() + 20s;
  while (!fs::exists(dir + "/rc") && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(20ms);
  std::this_thread::sleep_for(50ms);
  // The monitor did not disturb the run.
  EXPECT_EQ(Text(dir + "/rc"), "0\n") << Text(dir + "/launch.out");
}

TEST(Realtime, TheWholeLoopInOneProcessClosesWithinEveryPeriodAt20kHz) {
  // deploy/composed-all.yaml: each period the rate loop advances the stage and the chain runs to
  // the drive command on the same thread, over the memory bus, so every period's command is there
  // by the next period (none late), however loaded the host.
  const std::string dir = crest::test::TempDir("realtime_composed_all");
  const auto r = crest::test::CrestSplit(
      "launch " + kDeploy + "/composed-all.yaml --domain 105 --duration-s 0.5 --json --record " +
      dir + "/loop.csv --run-dir " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["recorded"].get<uint64_t>(), 10000u);
  EXPECT_EQ(j["components"]["plant_emulator"]["late"].get<uint64_t>(), 0u) << j.dump(2);
  const auto periods = Csv(dir + "/emulator_record.csv");
  ASSERT_EQ(periods.size(), 10000u);  // 9999 ticks and the stop
  EXPECT_EQ(periods.back()[4], "2");
  for (size_t i = 0; i + 1 < periods.size(); ++i)
    // Command k applied over k (latency_budget_samples: 0 in composed-all.yaml).
    ASSERT_EQ(std::stoll(periods[i][3]), static_cast<long long>(i)) << i;
}

}  // namespace
