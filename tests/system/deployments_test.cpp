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
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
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
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "two-host test did not run");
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

// Both hosts of lab (launched with extra, into dir) under way, then fault() once the stage has
// recorded 4000 samples: the seconds from the fault until each host's launcher ended (stage,
// analysis; -1 when one did not end within 40 s). Each host's stdout in dir/<host>.json, stderr in
// dir/<host>.out, exit code in dir/<host>.rc.
std::pair<double, double> FaultUnderWay(const TwoHosts& hosts, const std::string& lab,
                                        const std::string& dir, const std::string& extra,
                                        const std::function<bool()>& fault) {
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
  EXPECT_TRUE(fault());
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

// Issue 37, item 5: on a lost link Cyclone DDS wrote "ddsi_udp_conn_write ... failed" 319 times
// in 0.4 s, one for each port of the peer. Its log now reaches stderr throttled
// (transport/cyclonedds): no text of it, its port numbers left out, twice within a second (by the
// time of day that begins each line) by one process. Returns how many of its lines out holds.
size_t ExpectCycloneLogThrottled(const std::string& out) {
  std::map<std::string, double> last;  // text without ports -> when it was said (s of the day)
  size_t lines = 0;
  std::istringstream in(out);
  const std::regex line_format(
      R"(^\[(\d\d):(\d\d):(\d\d\.\d\d\d)\] \[cyclonedds ([^\]]+)\] \w+: (.*)$)");
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (!std::regex_match(line, m, line_format)) continue;
    const double at = std::stoi(m[1]) * 3600.0 + std::stoi(m[2]) * 60.0 + std::stod(m[3]);
    // Each process throttles its own: by process, then text.
    std::string text = m[4].str() + " " + std::regex_replace(m[5].str(), std::regex(":\\d+"), ":*");
    if (const size_t held = text.find(" (and "); held != std::string::npos) text.resize(held);
    if (m[5].str().front() == '(') continue;  // what was held back, said at the end
    ++lines;
    if (const auto it = last.find(text); it != last.end()) {
      EXPECT_GE(at - it->second, 0.999) << "said twice within a second: " << line;
    }
    last[text] = at;
  }
  return lines;
}

// deploy/local.yaml with a peer that cannot be reached (10.255.255.1, beside 127.0.0.1): Cyclone
// DDS fails its every discovery send there, to each of the peer's 32 ports, and once wrote a line
// for each; now one a second, the rest counted.
TEST(Logs, AnUnreachablePeersFailedSendsAreOneLineASecond) {
  const std::string dir = crest::test::TempDir("log_flood");
  const std::string deploy = Variant("local.yaml", dir + "/local.yaml",
                                     {{"peers: [127.0.0.1]", "peers: [127.0.0.1, 10.255.255.1]"}});
  const auto r = RunCommand(std::string(CREST_EXECUTABLE) + " launch " + deploy +
                            " --domain 33 --duration-s 3 --run-dir " + dir + "/run 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  const size_t lines = ExpectCycloneLogThrottled(r.out);
  EXPECT_GE(lines, 5u) << r.out;  // five processes (and the launcher) say it
  EXPECT_NE(r.out.find("ddsi_udp_conn_write to udp/10.255.255.1:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("more like it since"), std::string::npos) << r.out;
  std::cout << "an unreachable peer: " << lines << " lines of Cyclone DDS's log in a 3 s run\n";
}

std::pair<double, double> CutTheLinkUnderWay(const TwoHosts& hosts, const std::string& lab,
                                             const std::string& dir, const std::string& extra) {
  return FaultUnderWay(hosts, lab, dir, extra, [&] { return hosts.Cut(); });
}

TEST(TwoHosts, CuttingTheLinkUnderARemoteControllerIsDetectedAndTheActuatorGoesSafe) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "link test did not run");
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
  const size_t logged = ExpectCycloneLogThrottled(Text(dir + "/stage.out")) +
                        ExpectCycloneLogThrottled(Text(dir + "/analysis.out"));
  std::cout << "realtime, link cut: the stage host ended " << stage_s << " s after, the far host "
            << analysis_s << " s after; " << logged << " lines of Cyclone DDS's log\n";
}

// Issue 37, item 1: with the link down in lockstep both hosts stalled and exited 1 only when
// --timeout-s ran out, the far processes 0, with no safe latch. Each host now watches the other's
// processes by their statuses: a host silent for the lease (1 s) fails every running component on
// the other, naming the host and what it runs; the stage stops at its safe value, both exit 1, and
// the stage's record stays .partial.
TEST(TwoHosts, CuttingTheLinkInLockstepFailsBothHostsWithinTheLeaseNamingTheOther) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "link test did not run");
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
  const size_t logged = ExpectCycloneLogThrottled(stage) + ExpectCycloneLogThrottled(analysis);
  std::cout << "lockstep, link cut: the stage host ended " << stage_s << " s after, the far host "
            << analysis_s << " s after (the lease is 1 s; --timeout-s 30); " << logged
            << " lines of Cyclone DDS's log\n";
}

// Issue 37, item 1: the far host's launcher killed (kill -9) or interrupted (Ctrl-C) under way.
// Killed, its processes end with it (each gets SIGHUP when its launcher dies); interrupted, the
// launcher stops them (SIGTERM); either way each says in its last status that it stopped short of
// its end. Before, the stage host took the far identifier's "finished" at sample 4799 of 600000 as
// its end and ran on to "ok true". Now the stage host fails on that status (at once, not a lease
// later), names the component, its host and why, latches safe, and nothing of the far host is
// left running.
TEST(TwoHosts, AFarLauncherKilledOrInterruptedFailsTheStageHostNamingWhy) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "far-launcher test did not run");
  for (const auto& [signal, domain, rc, why] :
       {std::tuple{"KILL", 109, "137\n", "failed: hung up at sample "},
        std::tuple{"INT", 111, "1\n", "failed: stopped by SIGTERM at sample "}}) {
    SCOPED_TRACE(signal);
    const std::string dir = crest::test::TempDir(std::string("two_hosts_far_") + signal);
    const std::string lab = Variant("lab-two-hosts.yaml", dir + "/lab.yaml", TwoHosts::Addresses());
    const std::string far =
        "'launc[h] " + lab + " .*--run-dir " + dir + "/analysis --host analysis'";
    const auto [stage_s, analysis_s] = FaultUnderWay(
        hosts, lab, dir, " --domain " + std::to_string(domain) + " --duration-s 30 --timeout-s 30",
        [&] {
          // The launcher alone (not the shell that started it: its command line matches too).
          return RunCommand("for p in $(pgrep -f " + far +
                            "); do [ \"$(cat /proc/$p/comm)\" = crest ] && kill -" + signal +
                            " $p && echo signalled; done")
                     .out == "signalled\n";
        });
    const std::string stage = Text(dir + "/stage.out");
    EXPECT_EQ(Text(dir + "/stage.rc"), "1\n") << stage;
    EXPECT_EQ(Text(dir + "/analysis.rc"), rc) << Text(dir + "/analysis.out");
    const std::string named =
        std::string("frequency_identifier (process identifier on host analysis) ") + why;
    EXPECT_NE(stage.find(named), std::string::npos) << stage;
    EXPECT_EQ(stage.find("no progress for"), std::string::npos) << stage;
    const auto summary = nlohmann::json::parse(Text(dir + "/stage.json"), nullptr, false);
    ASSERT_TRUE(summary.is_object()) << stage;
    // The actuator failed on it (its safe stop drove the safe value).
    EXPECT_NE(summary["components"]["actuator_output"]["last_error"].get<std::string>().find(named),
              std::string::npos)
        << summary.dump(2);
    EXPECT_NE(summary["failure"].get<std::string>().find("stopped before the run finished"),
              std::string::npos)
        << summary.dump(2);
    EXPECT_TRUE(fs::exists(dir + "/stage.csv.partial"));
    EXPECT_FALSE(fs::exists(dir + "/stage.csv"));
    // The far host's identifier went with its launcher.
    EXPECT_NE(RunCommand("pgrep -f -- '--domai[n] " + std::to_string(domain) + " '").exit_code, 0)
        << RunCommand("ps -ef | grep -- '--domai[n] " + std::to_string(domain) + " '").out;
    std::cout << "far launcher " << signal << ": the stage host ended " << stage_s << " s after\n";
  }
}

// deploy/ installed for one host in dir/<host> (cp -r, as the docs say), its lab file with these
// namespaces' addresses; returns the lab file.
std::string Installed(const std::string& dir, const std::string& host) {
  const std::string folder = dir + "/" + host;
  EXPECT_EQ(RunCommand("cp -r " + kDeploy + " " + folder).exit_code, 0);
  std::string text = Text(folder + "/lab-two-hosts.yaml");
  for (const auto& [from, to] : TwoHosts::Addresses())
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + 1))
      text.replace(at, from.size(), to);
  std::ofstream(folder + "/lab-two-hosts.yaml") << text;
  return folder + "/lab-two-hosts.yaml";
}

// Replaces the first `from` in file with `to`.
void Edit(const std::string& file, const std::string& from, const std::string& to) {
  std::string text = Text(file);
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " in " << file;
  text.replace(at, from.size(), to);
  std::ofstream(file) << text;
}

// The first 16 hex digits of sha256sum's digest of file.
std::string Sha256Of(const std::string& file) {
  return RunCommand("sha256sum " + file + " | cut -c1-16 | tr -d '\\n'").out;
}

// Issue 37, item 2: a far host with another parameter file (another reference amplitude) ran to
// "ok true" with a loop the stage host's crest simulate does not predict; one with another
// durability in its QoS file hung until the timeout, saying nothing. Each host now says, in its
// statuses, the digest of the deployment it has (runtime/deployment_digest.hpp), and each refuses
// to start when another's differs, naming the file and both digests (the SHA-256 of each host's
// file, as sha256sum gives it); a status the middleware cannot deliver for a QoS conflict is
// named by the vendor's incompatible-QoS report. Both hosts exit 1 within seconds, nothing is
// recorded.
TEST(TwoHosts, AFarHostWithAnotherParameterOrQosFileIsRefusedOnBothNamingTheFile) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "deployment-digest test did not run");
  struct Case {
    const char* name;
    int domain;
    const char* file;  // relative to the deploy folder
    std::function<void(const std::string& file)> edit;
  };
  for (const Case& c :
       {Case{"params", 114, "params/reset_controller.yaml",
             [](const std::string& file) {
               Edit(file, "amplitude_m: 1.0e-6", "amplitude_m: 2.0e-6");
             }},
        // The statuses' profile (health) transient-local on the far host, writer and reader.
        Case{"qos", 115, "qos/cyclonedds.xml", [](const std::string& file) {
               std::string xml = Text(file);
               const size_t from = xml.find("<qos_profile name=\"health\">");
               ASSERT_NE(from, std::string::npos);
               for (int i = 0; i < 2; ++i)
                 xml.replace(xml.find("VOLATILE_DURABILITY_QOS", from), 23,
                             "TRANSIENT_LOCAL_DURABILITY_QOS");
               std::ofstream(file) << xml;
             }}}) {
    SCOPED_TRACE(c.name);
    const std::string dir = crest::test::TempDir(std::string("two_hosts_digest_") + c.name);
    const std::string stage_lab = Installed(dir, "stage-install"),
                      far_lab = Installed(dir, "analysis-install");
    c.edit(dir + "/analysis-install/" + c.file);
    const std::string args = " --domain " + std::to_string(c.domain) +
                             " --duration-s 0.3 --timeout-s 30 --run-dir " + dir;
    const auto started = std::chrono::steady_clock::now();
    const auto r =
        RunCommand(hosts.InStage(std::string(CREST_EXECUTABLE) + " launch " + stage_lab + args +
                                 "/stage --host stage --record " + dir + "/stage.csv") +
                   " > " + dir + "/stage.out 2>&1 & " +
                   hosts.InAnalysis(std::string(CREST_EXECUTABLE) + " launch " + far_lab + args +
                                    "/analysis --host analysis") +
                   " > " + dir + "/analysis.out 2>&1; a=$?; wait $!; s=$?; echo $s $a");
    const double took =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    const std::string stage = Text(dir + "/stage.out"), far = Text(dir + "/analysis.out");
    EXPECT_EQ(r.out, "1 1\n") << stage << far;
    const std::string here = Sha256Of(dir + "/stage-install/" + c.file),
                      there = Sha256Of(dir + "/analysis-install/" + c.file);
    ASSERT_NE(here, there);
    // The stage host names the far host's file and both digests.
    EXPECT_NE(stage.find("refusing to start: process identifier on host analysis runs another "
                         "deployment (digest "),
              std::string::npos)
        << stage;
    EXPECT_NE(
        stage.find(std::string(c.file) + " differs: here " + here + ", on host analysis " + there),
        std::string::npos)
        << stage;
    if (std::string(c.name) == "params") {
      EXPECT_NE(
          far.find(std::string(c.file) + " differs: here " + there + ", on host stage " + here),
          std::string::npos)
          << far;
    } else {
      // The far host's status reader asks for a durability the stage's writers do not offer: it
      // hears no stage status at all, and names the conflict the middleware reported.
      EXPECT_NE(far.find("component_status: a reader here requests DURABILITY that a writer of "
                         "the topic elsewhere does not match"),
                std::string::npos)
          << far;
    }
    for (const std::string& out : {stage, far})
      EXPECT_EQ(out.find("no progress for"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir + "/stage.csv"));
    EXPECT_LT(took, 15.0);
    std::cout << c.name << ": both hosts refused " << took << " s after the start\n";
    for (const std::string& out : {stage, far})
      if (const size_t at = out.find("  FAILED: "); at != std::string::npos)
        std::cout << out.substr(at, out.find('\n', at) - at) << "\n";
  }
}

// Issue 37, item 4: a second stage launcher started by mistake (the same run id) was refused, but
// the run already going failed too and said "process emulator died". Now the second one listens
// before it starts anything, hears its host's part of the run running and is refused, naming
// what it heard; the run going on finishes ok and records what crest simulate records.
TEST(TwoHosts, AStrayLauncherForARunningHostIsRefusedAndTheRunGoesOnUndisturbed) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "stray-launcher test did not run");
  const std::string dir = crest::test::TempDir("two_hosts_stray");
  const std::string lab = Variant("lab-two-hosts.yaml", dir + "/lab.yaml", TwoHosts::Addresses());
  const std::string launch =
      std::string(CREST_EXECUTABLE) + " launch " + lab + " --domain 116 --duration-s 3 --run-dir ";
  RunCommand("(" +
             hosts.InStage(launch + dir + "/stage --host stage --record " + dir + "/stage.csv") +
             " > " + dir + "/stage.out 2>&1; echo $? > " + dir + "/stage/rc) > /dev/null 2>&1 & (" +
             hosts.InAnalysis(launch + dir + "/analysis --host analysis") + " > " + dir +
             "/analysis.out 2>&1; echo $? > " + dir + "/analysis/rc) > /dev/null 2>&1 &");
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (Lines(dir + "/stage.csv.partial") < 4000 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(20ms);
  ASSERT_GE(Lines(dir + "/stage.csv.partial"), 4000u) << Text(dir + "/stage.out");
  // The stray: the stage host's part again, into a folder of its own.
  const auto stray = RunCommand(
      hosts.InStage(launch + dir + "/stray --host stage --record " + dir + "/stray.csv") + " 2>&1");
  EXPECT_EQ(stray.exit_code, 2) << stray.out;
  EXPECT_NE(stray.out.find("host stage's part of run r"), std::string::npos) << stray.out;
  EXPECT_NE(stray.out.find("is already running (heard from "), std::string::npos) << stray.out;
  EXPECT_NE(stray.out.find("launcher@stage"), std::string::npos) << stray.out;
  EXPECT_NE(stray.out.find("a second launcher for one host is refused, and nothing was started"),
            std::string::npos)
      << stray.out;
  EXPECT_FALSE(fs::exists(dir + "/stray.csv.partial"));
  EXPECT_FALSE(fs::exists(dir + "/stray/launch.json"));
  // The run going on: undisturbed.
  EXPECT_EQ(WaitForExitCode(dir + "/stage"), "0\n") << Text(dir + "/stage.out");
  EXPECT_EQ(WaitForExitCode(dir + "/analysis"), "0\n") << Text(dir + "/analysis.out");
  const auto sim = Crest("simulate " + lab + " --duration-s 3 --record " + dir + "/simulate.csv");
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  EXPECT_EQ(Text(dir + "/stage.csv"), Text(dir + "/simulate.csv"));
}

// Issue 37, item 4: a far host's process killed and started again during the run (as a host
// restarted within the lease does, or systemd's restart of a unit). The rule: a process that left
// a run does not rejoin it. The new process hears the run under way and refuses to start, saying
// so; the stage host fails on the restart (its statuses say "configured" again), naming it, or on
// the old one's silence within the lease; its record stays .partial. (Before, a far host restarted
// never got its controller ready and the actuator dropped 228 commands, no cause named.)
TEST(TwoHosts, AFarProcessStartedAgainDuringTheRunIsRefusedAndTheStageFailsNamingTheRestart) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "restart test did not run");
  const std::string dir = crest::test::TempDir("two_hosts_restart");
  const std::string lab = Variant("lab-two-hosts.yaml", dir + "/lab.yaml", TwoHosts::Addresses());
  const auto [stage_s, analysis_s] =
      FaultUnderWay(hosts, lab, dir, " --domain 117 --duration-s 30 --timeout-s 30", [&] {
        // The old process killed (the pattern does not match this shell's own command line)...
        if (RunCommand("for p in $(pgrep -f -- '--process identifie[r] --domain 117 "
                       ".*--with-launcher'); do kill -KILL $p && echo killed; done")
                .out != "killed\n")
          return false;
        // ... and a new one started at once.
        return RunCommand("(" +
                          hosts.InAnalysis(std::string(CREST_EXECUTABLE) + " process " + lab +
                                           " --process identifier --domain 117 --duration-s 30 "
                                           "--run-dir " +
                                           dir + "/restarted") +
                          " > " + dir + "/restarted.out 2>&1; echo $? > " + dir +
                          "/restarted.rc) > /dev/null 2>&1 &")
                   .exit_code == 0;
      });
  const std::string stage = Text(dir + "/stage.out");
  EXPECT_EQ(Text(dir + "/stage.rc"), "1\n") << stage;
  // The new process's first statuses ("configured") name the restart; when none of them crossed
  // the link within the lease, the old one's silence does ("host analysis lost").
  const bool restart_named =
      stage.find(
          "frequency_identifier (process identifier on host analysis) restarted during "
          "the run (it reports ") != std::string::npos;
  EXPECT_TRUE(restart_named ||
              stage.find("host analysis lost: no status from process identifier") !=
                  std::string::npos)
      << stage;
  EXPECT_EQ(Text(dir + "/analysis.rc"), "1\n") << Text(dir + "/analysis.out");
  EXPECT_TRUE(fs::exists(dir + "/stage.csv.partial"));
  EXPECT_FALSE(fs::exists(dir + "/stage.csv"));
  // The new process: refused.
  for (const auto until = std::chrono::steady_clock::now() + 30s;
       !fs::exists(dir + "/restarted.rc") && std::chrono::steady_clock::now() < until;)
    std::this_thread::sleep_for(20ms);
  const std::string restarted = Text(dir + "/restarted.out");
  EXPECT_EQ(Text(dir + "/restarted.rc"), "1\n") << restarted;
  EXPECT_NE(restarted.find("refusing to start: the run is already under way ("), std::string::npos)
      << restarted;
  EXPECT_NE(restarted.find("a process that left a run, or comes after its start, cannot join it"),
            std::string::npos)
      << restarted;
  std::cout << "far process started again: the stage host ended " << stage_s << " s after, "
            << (restart_named ? "naming the restart" : "finding the host lost") << "\n";
}

// Issue 37, item 3: secured across hosts, 1 of 5 lockstep runs once lost the stage recorder's
// first 3900 samples and stalled (the start passed before the recorder's secure match was whole),
// and `crest security check` failed on a host's folder split as the docs said. Now each host gets
// its own folder (crest security export: exactly its processes' identities and the operator's),
// checked alone (check --host), and the start waits until every launcher's recorder heard the
// loop-signal writer's probe: 20 of 20 secured two-host runs record what crest simulate records.
TEST(TwoHosts, TwentySecuredStartsFromPerHostFoldersEachRecordWhatSimulateRecords) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "secured two-host test did not run");
  const std::string dir = crest::test::TempDir("two_hosts_secured");
  const std::string lab = Variant("lab-two-hosts.yaml", dir + "/lab.yaml", TwoHosts::Addresses());
  const auto init = Crest("security init " + lab + " --out " + dir + "/sec --domains 118-118");
  ASSERT_EQ(init.exit_code, 0) << init.out;
  std::map<std::string, std::set<std::string>> expected{
      {"stage", {"actuator", "controller", "emulator", "encoder", "operator"}},
      {"analysis", {"identifier", "operator"}}};
  for (const auto& [host, identities] : expected) {
    SCOPED_TRACE(host);
    const std::string out = dir + "/" + host + "-sec";
    const auto exported =
        Crest("security export " + dir + "/sec " + lab + " --host " + host + " --out " + out);
    ASSERT_EQ(exported.exit_code, 0) << exported.out;
    std::set<std::string> found;
    for (const auto& entry : fs::directory_iterator(out + "/identities"))
      found.insert(entry.path().filename().string());
    EXPECT_EQ(found, identities);
    for (const char* f : {"ca.pem", "governance_encrypt.p7s", "governance_sign.p7s"})
      EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
    const auto mine =
        Crest("security check " + out + " " + lab + " --host " + host + " --domain 118");
    EXPECT_EQ(mine.exit_code, 0) << mine.out;
    EXPECT_NE(mine.out.find("  ok\n"), std::string::npos) << mine.out;
    // The whole deployment's check on one host's folder: the other host's identities are missing.
    const auto whole = Crest("security check " + out + " " + lab + " --domain 118");
    EXPECT_EQ(whole.exit_code, 2) << whole.out;
    EXPECT_NE(whole.out.find("INVALID: " + out + "/identities/"), std::string::npos) << whole.out;
  }
  const auto sim = Crest("simulate " + lab + " --duration-s 0.3 --record " + dir + "/simulate.csv");
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  const std::string simulated = Text(dir + "/simulate.csv");
  int whole_runs = 0;
  double slowest_s = 0.0;
  for (int run = 0; run < 20; ++run) {
    const std::string at = dir + "/run" + std::to_string(run);
    // A fresh run id for each (the env inside overrides the one InStage gives).
    const std::string id =
        "secured-two-hosts-" + std::to_string(getpid()) + "-" + std::to_string(run);
    const std::string launch = "env CREST_RUN_ID=" + id + " " + CREST_EXECUTABLE + " launch " +
                               lab + " --domain 118 --duration-s 0.3 --timeout-s 30 --run-dir " +
                               at;
    const auto started = std::chrono::steady_clock::now();
    const auto r = RunCommand(hosts.InStage(launch + "/stage --security " + dir +
                                            "/stage-sec --host stage --record " + at + ".csv") +
                              " > " + at + ".stage.out 2>&1 & " +
                              hosts.InAnalysis(launch + "/analysis --security " + dir +
                                               "/analysis-sec --host analysis --json") +
                              " > " + at + ".analysis.json 2> " + at +
                              ".analysis.out; a=$?; wait $!; s=$?; echo $s $a");
    slowest_s =
        std::max(slowest_s,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    const auto analysis = nlohmann::json::parse(Text(at + ".analysis.json"), nullptr, false);
    const bool whole = r.out == "0 0\n" && Text(at + ".csv") == simulated && analysis.is_object() &&
                       analysis["recorded"].get<uint64_t>() == 6000u;
    EXPECT_TRUE(whole) << "run " << run << ": " << r.out << Text(at + ".stage.out")
                       << Text(at + ".analysis.out");
    whole_runs += whole ? 1 : 0;
  }
  EXPECT_EQ(whole_runs, 20);
  std::cout << "secured two-host lockstep: " << whole_runs
            << " of 20 starts recorded what crest simulate records; the slowest took " << slowest_s
            << " s\n";
}

// Issue 37, item 5: crest bench transport had no peer option, so a hop across hosts could not be
// measured. With --peer the echo runs on the far host (`crest bench echo --peer`), and the figures
// are one hop across the veth pair, raw UDP and Cyclone DDS.
TEST(TwoHosts, BenchTransportMeasuresAHopAcrossTheLinkToAPeersEcho) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "bench-peer test did not run");
  const std::string dir = crest::test::TempDir("bench_peer");
  for (const auto& [path, domain] : {std::pair{"udp", 119}, std::pair{"cyclonedds", 120}}) {
    SCOPED_TRACE(path);
    RunCommand("(" +
               hosts.InAnalysis(std::string(CREST_EXECUTABLE) + " bench echo --backend " + path +
                                " --peer " + TwoHosts::kStage + " --domain " +
                                std::to_string(domain)) +
               " > " + dir + "/" + path + ".echo 2>&1 & echo $! > " + dir + "/" + path +
               ".pid) > /dev/null 2>&1");
    std::this_thread::sleep_for(300ms);
    const auto r =
        RunCommand(hosts.InStage(std::string(CREST_EXECUTABLE) + " bench transport --backends " +
                                 path + " --peer " + TwoHosts::kAnalysis + " --domain " +
                                 std::to_string(domain) + " --samples 2000 --warmup 200 --json"));
    RunCommand("pkill -INT -f 'bench echo --backend " + std::string(path) + " --peer " +
               TwoHosts::kStage + "'");
    ASSERT_EQ(r.exit_code, 0) << r.out << Text(dir + "/" + path + ".echo");
    const auto j = nlohmann::json::parse(r.out, nullptr, false);
    ASSERT_TRUE(j.is_object()) << r.out;
    const auto& result = j["results"][0];
    EXPECT_EQ(result["path"], path);
    EXPECT_EQ(result["round_trips"].get<int>(), 2000);
    const double median = result["median_us"].get<double>();
    EXPECT_GT(median, 1.0);  // a veth hop, not a loopback one in this process
    EXPECT_LT(median, 5000.0);
    EXPECT_LE(result["lost"].get<int>(), 20) << result.dump(2);
    std::cout << path << " across the veth pair: one hop median " << median << " us, p99 "
              << result["p99_us"].get<double>() << " us, lost " << result["lost"] << "\n";
  }
}

// Issue 37, item 6: the docs said "copy the binary", but it needs about a dozen Debian runtime
// libraries, named nowhere. deploy/runtime-packages.txt lists them: every library that crest and
// the component binaries link (ldd) belongs (dpkg -S) to a package on the list, and every package
// on the list's linked part is one that some binary links.
TEST(Package, TheRuntimePackageListIsWhatTheBinariesLink) {
  std::set<std::string> listed, run_only;
  {
    std::istringstream in(Text(kDeploy + "/runtime-packages.txt"));
    bool linked_part = true;
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("# run, not linked", 0) == 0) linked_part = false;
      if (line.empty() || line[0] == '#') continue;
      (linked_part ? listed : run_only).insert(line);
    }
  }
  ASSERT_FALSE(listed.empty());
  const auto owners = RunCommand(
      "for b in " CREST_EXECUTABLE " " CREST_BINARY_DIR "/tools/crest-udp-floor " CREST_BINARY_DIR
      "/components/crest-*; do ldd $b | awk '/=>/ {print $3}'; done | sort -u | while read lib; do "
      "o=''; for p in \"$lib\" \"$(readlink -f $lib)\" \"$(echo $lib | sed 's#^/usr/lib#/lib#')\" "
      "\"$(readlink -f $lib | sed 's#^/usr/lib#/lib#')\"; do o=$(dpkg -S \"$p\" 2>/dev/null | cut "
      "-d: -f1 | head -1); [ -n \"$o\" ] && break; done; echo \"${o:-unowned:$lib}\"; done | sort "
      "-u");
  std::set<std::string> linked;
  std::istringstream in(owners.out);
  for (std::string owner; std::getline(in, owner);) {
    EXPECT_EQ(owner.rfind("unowned:", 0), std::string::npos) << "no package owns " << owner;
    linked.insert(owner);
  }
  for (const std::string& p : linked)
    EXPECT_TRUE(listed.count(p)) << p << " is linked but not in deploy/runtime-packages.txt";
  for (const std::string& p : listed)
    EXPECT_TRUE(linked.count(p)) << p << " is listed but no binary links it";
  for (const std::string& p : run_only)
    EXPECT_EQ(RunCommand("apt-cache show " + p + " > /dev/null 2>&1").exit_code, 0) << p;
  std::cout << linked.size() << " packages linked, " << run_only.size() << " run\n";
}

// Issue 37, item 1: the stage host started alone. It says every few seconds which components on
// which host it waits for, ends at its --timeout-s with exit 1 naming them, and its loop record
// stays .partial (it was written as loop.csv with 0 rows before).
TEST(TwoHosts, TheStageHostAloneSaysWhatItWaitsForAndEndsWithAPartialRecord) {
  const TwoHosts hosts;
  CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, "stage-alone test did not run");
  const std::string dir = crest::test::TempDir("two_hosts_stage_alone");
  const std::string lab = Variant("lab-two-hosts.yaml", dir + "/lab.yaml", TwoHosts::Addresses());
  const auto started = std::chrono::steady_clock::now();
  const auto r = RunCommand(hosts.InStage(std::string(CREST_EXECUTABLE) + " launch " + lab +
                                          " --host stage --domain 110 --timeout-s 12 --record " +
                                          dir + "/stage.csv --run-dir " + dir + "/stage") +
                            " 2>&1");
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(r.exit_code, 1) << r.out;
  // At least two waiting lines (every 5 s), each naming the missing process and its host.
  size_t waiting = 0;
  for (size_t at = r.out.find("frequency_identifier (process identifier on host analysis)");
       at != std::string::npos;
       at = r.out.find("frequency_identifier (process identifier on host analysis)", at + 1))
    ++waiting;
  EXPECT_GE(waiting, 2u) << r.out;
  EXPECT_LT(took, 20.0) << r.out;
  EXPECT_TRUE(fs::exists(dir + "/stage.csv.partial")) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/stage.csv")) << r.out;
  std::cout << r.out;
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

// A unit's ExecStart (deploy/systemd/<unit>) as this build runs it: %i, %% and the installed
// binary's path filled in, and the environment file's variables and systemd's INVOCATION_ID set.
std::string UnitCommand(const std::string& unit, const std::string& instance,
                        const std::string& deploy, int domain, const std::string& run_dir,
                        const std::string& invocation) {
  const std::string text = Text(kDeploy + "/systemd/" + unit);
  const size_t at = text.find("\nExecStart=");
  EXPECT_NE(at, std::string::npos) << unit;
  std::string command = text.substr(at + 11, text.find('\n', at + 1) - at - 11);
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"/usr/local/bin/crest", CREST_EXECUTABLE}, {"%i", instance}, {"%%", "%"}})
    for (size_t i = 0; (i = command.find(from, i)) != std::string::npos; i += to.size())
      command.replace(i, from.size(), to);
  return "env CREST_DEPLOY=" + deploy + " CREST_DOMAIN=" + std::to_string(domain) +
         " CREST_RUN_DIR=" + run_dir + " INVOCATION_ID=" + invocation + " " + command;
}

TEST(Systemd, TheUnitTemplateRunsEveryProcessOfADeploymentWithoutALauncher) {
  // deploy/systemd/crest@.service's ExecStart for each process of deploy/local.yaml: the five
  // start, find each other and finish, each recording into a folder of its own for this start.
  const std::string dir = crest::test::TempDir("systemd");
  std::string script = "pids=''; ";
  for (const std::string process : {"emulator", "encoder", "controller", "actuator", "identifier"})
    script += UnitCommand("crest@.service", process, kDeploy + "/local.yaml", 102, dir, "first") +
              " > " + dir + "/" + process + ".log 2>&1 & pids=\"$pids $!\"; ";
  script += "rc=0; for p in $pids; do wait $p || rc=1; done; echo $rc";
  const auto r = RunCommand(script);
  EXPECT_EQ(r.out, "0\n") << Text(dir + "/controller.log") << Text(dir + "/emulator.log");
  EXPECT_NE(Text(dir + "/controller.log").find("reset_controller: 24000 samples, 0 sequence gaps"),
            std::string::npos)
      << Text(dir + "/controller.log");
  // CREST_RUN_DIR/identifier/<UTC start>Z-<invocation id>/identifier_raw.csv
  std::vector<fs::path> starts;
  for (const auto& e : fs::directory_iterator(dir + "/identifier")) starts.push_back(e.path());
  ASSERT_EQ(starts.size(), 1u);
  EXPECT_TRUE(std::regex_match(starts[0].filename().string(), std::regex(R"(\d{8}T\d{6}Z-first)")))
      << starts[0];
  EXPECT_TRUE(fs::exists(starts[0] / "identifier_raw.csv"));
  EXPECT_TRUE(fs::exists(starts[0] / "process-identifier.json"));
}

// Issue 37, item 6: a unit's second start silently overwrote identifier_raw.csv. A process
// without a launcher now claims its run folder as a launcher does; a second start into it is
// refused (exit 2) and the first's records are kept byte for byte. (The units give each start a
// folder of its own, so their second start records beside the first.)
TEST(Systemd, ASecondStartIntoAProcessesRunFolderIsRefusedAndTheRecordsAreKept) {
  const std::string dir = crest::test::TempDir("second_start");
  // The five processes of local.yaml by hand, each into dir/<process>, twice.
  auto start = [&](const std::string& tag) {
    std::string script = "pids=''; ";
    for (const std::string process :
         {"emulator", "encoder", "controller", "actuator", "identifier"})
      script += std::string(CREST_EXECUTABLE) + " process " + kDeploy + "/local.yaml --process " +
                process + " --domain 103 --duration-s 0.2 --exit-when-finished --run-dir " + dir +
                "/" + process + " > " + dir + "/" + process + "." + tag +
                ".log 2>&1 & pids=\"$pids $!\"; ";
    return RunCommand(script + "for p in $pids; do wait $p; echo $?; done").out;
  };
  ASSERT_EQ(start("first"), "0\n0\n0\n0\n0\n") << Text(dir + "/identifier.first.log");
  const std::string raw = Text(dir + "/identifier/identifier_raw.csv");
  ASSERT_FALSE(raw.empty());
  EXPECT_EQ(start("second"), "2\n2\n2\n2\n2\n");
  const std::string refused = Text(dir + "/identifier.second.log");
  EXPECT_NE(refused.find("--run-dir " + dir +
                         "/identifier holds an earlier run "
                         "(process-identifier.json); it is kept: give each start a folder of its "
                         "own"),
            std::string::npos)
      << refused;
  EXPECT_EQ(Text(dir + "/identifier/identifier_raw.csv"), raw);
}

// The launcher's unit (deploy/systemd/crest-launch@.service): one host's part with its launcher,
// the records (the loop's too) and the summary in a folder of its own per start.
TEST(Systemd, TheLauncherUnitKeepsEachStartsRecordsInAFolderOfItsOwn) {
  const std::string dir = crest::test::TempDir("systemd_launch");
  for (const std::string invocation : {"one", "two"}) {
    const auto r = RunCommand(UnitCommand("crest-launch@.service", "local", kDeploy + "/local.yaml",
                                          104, dir, invocation) +
                              " 2>&1");
    EXPECT_EQ(r.exit_code, 0) << r.out;
  }
  std::vector<fs::path> starts;
  for (const auto& e : fs::directory_iterator(dir + "/launch-local")) starts.push_back(e.path());
  ASSERT_EQ(starts.size(), 2u);
  for (const fs::path& start : starts) {
    EXPECT_EQ(Lines((start / "loop.csv").string()), 24001u) << start;
    const auto summary =
        nlohmann::json::parse(Text((start / "launch.json").string()), nullptr, false);
    ASSERT_TRUE(summary.is_object()) << start;
    EXPECT_TRUE(summary["ok"].get<bool>()) << summary.dump(2);
    EXPECT_TRUE(fs::exists(start / "identifier_raw.csv"));
  }
}

// Issue 37, item 6: the unit ran as root with no hardening (`systemd-analyze security`: 9.6
// UNSAFE). Both units now run unprivileged with the two capabilities a realtime loop needs, and
// score at most 5 (systemd's own offline analysis of the unit files).
TEST(Systemd, BothUnitsScoreAtMostFiveInSystemdsSecurityAnalysis) {
  const std::string dir = crest::test::TempDir("systemd_analyze");
  for (const std::string unit : {"crest@.service", "crest-launch@.service"}) {
    SCOPED_TRACE(unit);
    fs::copy_file(kDeploy + "/systemd/" + unit, dir + "/" + unit);
    const auto r =
        RunCommand("systemd-analyze security --offline=yes " + dir + "/" + unit + " 2>&1");
    std::smatch m;
    ASSERT_TRUE(
        std::regex_search(r.out, m, std::regex(R"(Overall exposure level for \S+: ([0-9.]+))")))
        << r.out;
    const double score = std::stod(m[1]);
    EXPECT_LE(score, 5.0) << r.out;
    for (const char* setting : {"User=crest", "NoNewPrivileges=yes", "ProtectSystem=strict",
                                "AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK", "Restart=no"})
      EXPECT_NE(Text(kDeploy + "/systemd/" + unit).find(std::string("\n") + setting + "\n"),
                std::string::npos)
          << setting;
    std::cout << unit << ": systemd-analyze security " << score << "\n";
  }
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
