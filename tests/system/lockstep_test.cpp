// The five components as separate processes in lockstep (crest launch deploy/local.yaml) against
// the same loop in one process (crest simulate): the loop-signal records must be identical byte
// for byte, on Fast DDS, on Cyclone DDS and with the processes split across the two; a live
// update lands on the sample it names in both; an uncertified update is refused and the loop runs
// on; bad deployments are refused before any process starts. Every test has its own DDS domain.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

using crest::test::Crest;
using crest::test::CrestSplit;
using crest::test::Text;
namespace fs = std::filesystem;

const std::string kLocal = CREST_SOURCE_DIR "/deploy/local.yaml";
// 10000 samples: the tracking burst and the first identification lines.
constexpr double kDurationS = 0.5;
const std::string kDuration = " --duration-s 0.5";

std::string Read(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Lines of a CSV record (header first).
std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// crest simulate of local.yaml with optional extra arguments; the record's text.
std::string Simulate(const std::string& name, const std::string& extra = "") {
  const std::string record = crest::test::TempDir("sim_" + name) + "/loop.csv";
  const auto r = Crest("simulate " + kLocal + kDuration + " --record " + record + extra);
  EXPECT_EQ(r.exit_code, 0) << r.out;
  return Read(record);
}

struct Launched {
  int exit_code;
  nlohmann::json summary;
  std::string record;
  std::string log;
  std::string dir;
};

Launched Launch(const std::string& name, int domain, const std::string& extra = "") {
  const std::string dir = crest::test::TempDir("launch_" + name);
  const auto r = CrestSplit("launch " + kLocal + kDuration + " --domain " + std::to_string(domain) +
                            " --record " + dir + "/loop.csv --run-dir " + dir +
                            " --json --timeout-s 30" + extra);
  Launched l{r.exit_code, nlohmann::json::parse(r.out, nullptr, false), Read(dir + "/loop.csv"),
             r.err, dir};
  return l;
}

const std::string& Reference() {
  static const std::string text = Simulate("reference");
  return text;
}

void ExpectIdentical(const std::string& launched, const std::string& simulated) {
  const auto a = Lines(launched), b = Lines(simulated);
  ASSERT_EQ(b.size(), static_cast<size_t>(kDurationS * 20000) + 1);
  ASSERT_EQ(a.size(), b.size()) << "records of different length";
  for (size_t i = 0; i < a.size(); ++i)
    ASSERT_EQ(a[i], b[i]) << "first difference at line " << i + 1;
  EXPECT_EQ(launched, simulated);
}

class Determinism : public ::testing::TestWithParam<std::pair<std::string, int>> {};

TEST_P(Determinism, FiveProcessesInLockstepRecordExactlyWhatOneProcessComputes) {
  const auto [bus, domain] = GetParam();
  const Launched l = Launch("det_" + std::to_string(domain), domain, " --bus " + bus);
  ASSERT_EQ(l.exit_code, 0) << l.log;
  ASSERT_TRUE(l.summary.is_object()) << l.log;
  EXPECT_TRUE(l.summary["ok"].get<bool>());
  EXPECT_EQ(l.summary["recorded"].get<uint64_t>(), 10000u);
  // Each process's CPU time (getrusage of the child): the launcher's figure for the loop's cost.
  double cpu_s = 0.0;
  for (const auto& p : l.summary["processes"]) {
    EXPECT_TRUE(p["ok"].get<bool>()) << p.dump();
    EXPECT_GT(p["cpu_s"].get<double>(), 0.0) << p.dump();
    cpu_s += p["cpu_s"].get<double>();
  }
  EXPECT_DOUBLE_EQ(l.summary["cpu_s"].get<double>(), cpu_s);
  EXPECT_DOUBLE_EQ(l.summary["cpu_us_per_sample"].get<double>(),
                   1e6 * cpu_s / l.summary["recorded"].get<double>());
  ExpectIdentical(l.record, Reference());
}

INSTANTIATE_TEST_SUITE_P(
    Buses, Determinism,
    ::testing::Values(
        std::make_pair(std::string("cyclonedds"), 60), std::make_pair(std::string("fastdds"), 61),
        std::make_pair(std::string("emulator=fastdds,encoder=cyclonedds,controller=fastdds,"
                                   "actuator=cyclonedds,identifier=fastdds"),
                       62)),
    [](const auto& param_info) {
      return param_info.param.second == 60   ? std::string("cyclonedds")
             : param_info.param.second == 61 ? std::string("fastdds")
                                             : std::string("mixed");
    });

TEST(LiveUpdate, ANewPIsAppliedAtTheSampleItNamesInBothRuns) {
  const std::string update = " --update 5000:p=0.25";
  const Launched l = Launch("update", 63, update);
  ASSERT_EQ(l.exit_code, 0) << l.log;
  ASSERT_EQ(l.summary["config_status"].size(), 1u) << l.summary.dump(2);
  EXPECT_TRUE(l.summary["config_status"][0]["accepted"].get<bool>());
  EXPECT_EQ(l.summary["config_status"][0]["applied_at_k"].get<uint64_t>(), 5000u);
  // Who sent it is in the run's log with the controller's answer (issue 35, item 1).
  EXPECT_NE(l.log.find("reset_controller: configuration 1 from " + crest::test::ThisUserAtHost() +
                       ", crest launch --update applied at sample 5000"),
            std::string::npos)
      << l.log;

  const auto sim = Crest("simulate " + kLocal + kDuration + update + " --json");
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  const auto j = nlohmann::json::parse(sim.out);
  ASSERT_EQ(j["updates"].size(), 1u) << sim.out;
  EXPECT_TRUE(j["updates"][0]["accepted"].get<bool>());
  EXPECT_EQ(j["updates"][0]["applied_at_k"].get<uint64_t>(), 5000u);

  const std::string simulated = Simulate("update", update);
  ExpectIdentical(l.record, simulated);
  // The update changed the loop from sample 5000 on and nothing before it.
  const auto updated = Lines(simulated), base = Lines(Reference());
  for (size_t i = 1; i <= 5000; ++i) ASSERT_EQ(updated[i], base[i]) << "line " << i + 1;
  size_t differing = 0;
  for (size_t i = 5001; i < base.size(); ++i) differing += updated[i] != base[i];
  EXPECT_GT(differing, 4000u);
}

// A 6 s lockstep run of local.yaml (120000 samples) attacked once it is going by
// crest_test_attacker with attack ("controller_config ...", "loop_signals ..."); what the launcher
// printed, once the run has ended with exit_code, and its record (at record under dir) checked
// against crest simulate's of the same run, byte for byte: the attack changed nothing.
std::string AttackedRun(const std::string& dir, int domain, const std::string& attack,
                        const std::string& exit_code, const std::string& record) {
  EXPECT_GT(crest::test::StartRealtimeRun(dir, domain, "controller", 6.0, "", kLocal), 0)
      << Text(dir + "/out");
  const auto a =
      crest::test::RunCommand(std::string(CREST_TEST_ATTACKER) + " " + std::to_string(domain) +
                              " " + crest::test::RunPartition(dir) + " " + attack);
  EXPECT_EQ(a.exit_code, 0) << a.out;
  EXPECT_EQ(crest::test::WaitForExitCode(dir), exit_code);
  const auto sim = Crest("simulate " + kLocal + " --duration-s 6 --record " + dir + "/sim.csv");
  EXPECT_EQ(sim.exit_code, 0) << sim.out;
  EXPECT_EQ(Lines(Text(dir + "/" + record)).size(), 120001u);
  EXPECT_TRUE(Text(dir + "/" + record) == Text(dir + "/sim.csv")) << "the records differ";
  return Text(dir + "/out");
}

// Issue 35, finding 1: a participant that joined after the start published updates, and the
// controller's gate, which had heard no launcher (silent without --update), took its writer for
// the launcher's: "configuration 900 applied at sample 60000", the stage at the drive limit. Every
// launcher now proves its writer before the start (an update or a probe) and only it is heard:
// the late writer's updates are dropped and counted, the run says so (exit 1), and the loop is
// the unattacked one, sample for sample.
TEST(LiveUpdate, AWriterThatJoinsAfterTheStartIsNeverHeard) {
  // p = 0.25 at sample 100000, for 1.5 s: certified, so it would have been applied.
  const std::string out = AttackedRun(crest::test::TempDir("late_writer"), 190,
                                      "controller_config 100000 0.25 1500", "1\n", "loop.csv");
  EXPECT_EQ(out.find("applied"), std::string::npos) << out;
  EXPECT_NE(out.find("FAILED: samples were dropped or the stage tripped: reset_controller "
                     "invalid_dropped"),
            std::string::npos)
      << out;
}

// Issue 35, item 1: a reference is bounded by the drive it needs, not only by the travel (finding
// 12: 69 mm held the drive at its limit 10 for 2000 ticks). crest launch refuses it before anything
// starts; crest simulate refuses it as the controller process does, and runs on without it.
TEST(LiveUpdate, AReferenceTheStageWouldFollowSaturatedIsRefused) {
  const auto launch = Crest("launch " + kLocal + kDuration + " --domain 65 --update 5000:r=0.069");
  EXPECT_EQ(launch.exit_code, 2) << launch.out;
  EXPECT_NE(launch.out.find("--update: reference.position_m = 0.069 m needs a drive of 18.44"),
            std::string::npos)
      << launch.out;
  EXPECT_EQ(launch.out.find("configured"), std::string::npos) << "a process started";
  const auto sim = Crest("simulate " + kLocal + kDuration + " --update 5000:r=0.069 --json");
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  const auto j = nlohmann::json::parse(sim.out);
  ASSERT_EQ(j["updates"].size(), 1u) << sim.out;
  EXPECT_FALSE(j["updates"][0]["accepted"].get<bool>());
  EXPECT_NE(j["updates"][0]["reason"].get<std::string>().find(
                "beyond the actuator's limit 10: the stage would follow it saturated (at most "
                "0.03741684235 m here)"),
            std::string::npos)
      << sim.out;
}

// Issue 35, item 1 with several hosts: the controller's gate admitted any controller_config writer
// it heard first, since the launchers of a multi-host run proved none before the start. Now the
// configuration host's launcher alone writes it (a probe when it has nothing to say) and is proven
// before the start: an update from a participant that joins later is dropped and counted, and the
// loop is crest simulate's, sample for sample. The lab, lockstep, with the controller on the far
// host, both hosts on loopback; --update on the other host is refused naming the right one.
TEST(LiveUpdate, WithTwoHostsOnlyTheControllersHostsLauncherIsHeard) {
  const std::string dir = crest::test::TempDir("two_host_update");
  const std::string lab = crest::test::Variant(
      "lab-two-hosts.yaml", dir + "/lab.yaml",
      {{"192.168.10.10", "127.0.0.1"},
       {"192.168.10.20", "127.0.0.1"},
       {"      controller: { bus: cyclonedds, components: [reset_controller] }\n", ""},
       {"      identifier: { bus: cyclonedds, components: [frequency_identifier] }",
        "      identifier: { bus: cyclonedds, components: [frequency_identifier] }\n"
        "      controller: { bus: cyclonedds, components: [reset_controller] }"}});
  const std::string launch = "CREST_RUN_ID=two-host-update-run-178 " +
                             std::string(CREST_EXECUTABLE) + " launch " + lab +
                             " --domain 178 --duration-s 6 --timeout-s 30";
  const auto wrong = crest::test::RunCommand(launch + " --host stage --update 5000:p=0.25 2>&1");
  EXPECT_EQ(wrong.exit_code, 2) << wrong.out;
  EXPECT_NE(wrong.out.find("--update: live updates are sent by the launcher of host analysis, "
                           "where the controller runs; give --update there"),
            std::string::npos)
      << wrong.out;
  crest::test::RunCommand(
      "(" + launch + " --host stage --record " + dir + "/loop.csv --run-dir " + dir + "/stage > " +
      dir + "/stage.out 2>&1; echo $? > " + dir + "/stage.rc) > /dev/null 2>&1 & (" + launch +
      " --host analysis --run-dir " + dir + "/analysis > " + dir +
      "/analysis.out 2>&1; echo $? > " + dir + "/analysis.rc) > /dev/null 2>&1 &");
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (crest::test::Lines(dir + "/loop.csv.partial") < 4000 &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_GE(crest::test::Lines(dir + "/loop.csv.partial"), 4000u) << Text(dir + "/stage.out");
  const auto a = crest::test::RunCommand(std::string(CREST_TEST_ATTACKER) + " 178 " +
                                         crest::test::RunPartition(dir + "/stage") +
                                         " controller_config 100000 0.25 1500");
  EXPECT_EQ(a.exit_code, 0) << a.out;
  while (!(fs::exists(dir + "/stage.rc") && fs::exists(dir + "/analysis.rc")) &&
         std::chrono::steady_clock::now() < until + std::chrono::seconds(30))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::string out = Text(dir + "/analysis.out");
  EXPECT_EQ(Text(dir + "/analysis.rc"), "1\n") << out;
  EXPECT_EQ(out.find("applied"), std::string::npos) << out;
  EXPECT_NE(out.find("FAILED: samples were dropped or the stage tripped: reset_controller "
                     "invalid_dropped"),
            std::string::npos)
      << out;
  const auto sim = Crest("simulate " + lab + " --duration-s 6 --record " + dir + "/sim.csv");
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  const std::string record =
      fs::exists(dir + "/loop.csv") ? dir + "/loop.csv" : dir + "/loop.csv.partial";
  EXPECT_EQ(crest::test::Lines(record), 120001u) << Text(dir + "/stage.out");
  EXPECT_TRUE(Text(record) == Text(dir + "/sim.csv")) << "the records differ";

  // The controller's host's --update is heard and applied at its sample, as crest simulate does.
  const std::string again = "CREST_RUN_ID=two-host-update-run-178-b " +
                            std::string(CREST_EXECUTABLE) + " launch " + lab +
                            " --domain 178 --duration-s 0.5 --timeout-s 30";
  const auto both = crest::test::RunCommand(
      "(" + again + " --host stage --record " + dir + "/update.csv --run-dir " + dir +
      "/stage_update > " + dir + "/stage_update.out 2>&1; echo $? > " + dir +
      "/stage_update.rc) > /dev/null 2>&1 & " + again +
      " --host analysis --update 5000:p=0.25 --json --run-dir " + dir + "/analysis_update 2> " +
      dir + "/analysis_update.err");
  for (int i = 0; i < 1500 && !fs::exists(dir + "/stage_update.rc"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(Text(dir + "/stage_update.rc"), "0\n") << Text(dir + "/stage_update.out");
  const size_t json_at = both.out.find("{\n");
  ASSERT_NE(json_at, std::string::npos) << both.out;
  const auto j = nlohmann::json::parse(both.out.substr(json_at), nullptr, false);
  ASSERT_TRUE(j.is_object()) << both.out << Text(dir + "/analysis_update.err");
  ASSERT_EQ(j["config_status"].size(), 1u) << j.dump(2);
  EXPECT_EQ(j["config_status"][0]["applied_at_k"].get<uint64_t>(), 5000u);
  const auto updated =
      Crest("simulate " + lab + " --duration-s 0.5 --update 5000:p=0.25 --record " + dir +
            "/update_sim.csv");
  ASSERT_EQ(updated.exit_code, 0) << updated.out;
  EXPECT_TRUE(Text(dir + "/update.csv") == Text(dir + "/update_sim.csv"))
      << Text(dir + "/stage_update.out");
}

// Issue 35, finding 10: a stopped reliable reader stalled lockstep at 118000 of 120000 with "no
// progress" and no cause. The launcher now names the process the kernel holds stopped and the
// component furthest behind, which the loop waits for.
TEST(Lockstep, AStalledRunNamesTheStoppedProcessAndTheComponentFurthestBehind) {
  const std::string dir = crest::test::TempDir("stalled_reader");
  const std::string launch = std::string(CREST_EXECUTABLE) + " launch " + kLocal +
                             " --domain 66 --duration-s 6 --timeout-s 3 --record " + dir +
                             "/loop.csv --run-dir " + dir;
  crest::test::RunCommand("(" + launch + " > " + dir + "/out 2>&1; echo $? > " + dir +
                          "/rc) > /dev/null 2>&1 &");
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (crest::test::Lines(dir + "/loop.csv.partial") < 4000 &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_GE(crest::test::Lines(dir + "/loop.csv.partial"), 4000u) << Text(dir + "/out");
  const auto stop =
      crest::test::RunCommand("pkill -STOP -f -- '--proces[s] identifier --domain 66 '; echo $?");
  ASSERT_EQ(stop.out, "0\n");
  EXPECT_EQ(crest::test::WaitForExitCode(dir), "1\n") << Text(dir + "/out");
  crest::test::RunCommand("pkill -CONT -f -- '--proces[s] identifier --domain 66 '");
  const std::string out = Text(dir + "/out");
  EXPECT_NE(out.find("FAILED: no progress for 3 s (recorded "), std::string::npos) << out;
  EXPECT_NE(out.find(" samples); stopped (SIGSTOP or a debugger): process identifier; furthest "
                     "behind: frequency_identifier at sample "),
            std::string::npos)
      << out;
  EXPECT_NE(out.find(" (process identifier)"), std::string::npos) << out;
}

TEST(LiveUpdate, AnUncertifiedUpdateIsRefusedAndTheLoopRunsOn) {
  const std::string update = " --update 5000:p=0";  // full reset: never certifiable (issue 3)
  const Launched l = Launch("refused", 64, update);
  ASSERT_EQ(l.exit_code, 0) << l.log;
  ASSERT_EQ(l.summary["config_status"].size(), 1u) << l.summary.dump(2);
  EXPECT_FALSE(l.summary["config_status"][0]["accepted"].get<bool>());
  EXPECT_NE(l.summary["config_status"][0]["reason"].get<std::string>().find("not certified"),
            std::string::npos);
  EXPECT_NE(l.log.find("refused"), std::string::npos) << "the controller says so in its log";
  ExpectIdentical(l.record, Reference());

  const auto sim = Crest("simulate " + kLocal + kDuration + update + " --json");
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  EXPECT_FALSE(nlohmann::json::parse(sim.out)["updates"][0]["accepted"].get<bool>());
}

// A new reference from sample 5000: r is the old one's before it and the new one's from it on, in
// the distributed run and in crest simulate alike, byte for byte.
TEST(LiveUpdate, ANewReferenceIsAppliedAtTheSampleItNamesInBothRuns) {
  const std::string update = " --update 5000:r=2e-6";
  const Launched l = Launch("reference", 59, update);
  ASSERT_EQ(l.exit_code, 0) << l.log;
  ASSERT_EQ(l.summary["config_status"].size(), 1u) << l.summary.dump(2);
  EXPECT_TRUE(l.summary["config_status"][0]["accepted"].get<bool>());
  EXPECT_EQ(l.summary["config_status"][0]["applied_at_k"].get<uint64_t>(), 5000u);
  const std::string simulated = Simulate("reference", update);
  ExpectIdentical(l.record, simulated);
  const auto updated = Lines(simulated), base = Lines(Reference());
  for (size_t i = 1; i <= 5000; ++i) ASSERT_EQ(updated[i], base[i]) << "line " << i + 1;
  // Column 3 is r: 2e-6 from sample 5000 (line 5002) to the end.
  for (size_t i = 5001; i < updated.size(); ++i) {
    std::stringstream row(updated[i]);
    std::string k, t, r;
    std::getline(row, k, ',');
    std::getline(row, t, ',');
    std::getline(row, r, ',');
    ASSERT_EQ(std::stod(r), 2e-6) << "line " << i + 1;
  }
  // A reference beyond any stage's travel is refused before the run starts, and named (the unit
  // test ReferenceTextReadsBackExactlyAndBadOnesAreNamed checks a supervisor's own travel).
  for (const std::string& command : {"simulate " + kLocal, "launch " + kLocal + " --domain 59"}) {
    const auto far = Crest(command + kDuration + " --update 5000:r=2");
    EXPECT_NE(far.exit_code, 0) << command;
    EXPECT_NE(far.out.find("--update:1: reference.position_m = 2 must be within +-1 m"),
              std::string::npos)
        << far.out;
  }
}

// A copy of local.yaml in its own folder with one edit, and the parameter files it names.
std::string BrokenDeploy(const std::string& name, const std::string& from, const std::string& to) {
  const std::string dir = crest::test::TempDir("bad_" + name);
  fs::copy(CREST_SOURCE_DIR "/deploy/params", dir + "/params");
  fs::copy(CREST_SOURCE_DIR "/deploy/designs", dir + "/designs");
  fs::copy(CREST_SOURCE_DIR "/deploy/qos", dir + "/qos");
  std::string text = Read(kLocal);
  if (!from.empty()) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  std::ofstream(dir + "/local.yaml") << text;
  return dir;
}

void ExpectRefusedBeforeStarting(const std::string& dir, const std::string& what,
                                 int exit_code = 2) {
  const auto r = Crest("launch " + dir + "/local.yaml --domain 65 --run-dir " + dir + kDuration);
  EXPECT_EQ(r.exit_code, exit_code) << r.out;
  EXPECT_NE(r.out.find(what), std::string::npos) << "the message should name " << what << ":\n"
                                                 << r.out;
  EXPECT_EQ(r.out.find("configured"), std::string::npos) << "a process started:\n" << r.out;
}

TEST(BadDeployment, IsRefusedWithAClearErrorBeforeAnyProcessStarts) {
  ExpectRefusedBeforeStarting(BrokenDeploy("unknown", "components: [encoder_acquisition]",
                                           "components: [encoder_acquisiton]"),
                              "encoder_acquisiton");
  ExpectRefusedBeforeStarting(
      BrokenDeploy("missing", "params/actuator_output.yaml", "params/actuator.yaml"),
      "params/actuator.yaml");
  ExpectRefusedBeforeStarting(BrokenDeploy("twice", "components: [frequency_identifier]",
                                           "components: [frequency_identifier, reset_controller]"),
                              "reset_controller appears in processes");
  ExpectRefusedBeforeStarting(
      BrokenDeploy("key", "sample_rate_hz: 20000", "sample_rate_hz: 20000\nsample_time_s: 5e-5"),
      "sample_time_s");
  {
    const std::string dir = BrokenDeploy("param_key", "", "");
    std::ofstream(dir + "/params/actuator_output.yaml", std::ios::app) << "slew_rate: 3\n";
    ExpectRefusedBeforeStarting(dir, "slew_rate");
  }
  {
    // The paper's controller with full reset (p = 0): designed, but never certified.
    const std::string dir = BrokenDeploy("uncertified", "", "");
    std::string design = Read(dir + "/designs/paper_table1.yaml");
    design.replace(design.find("p: 0.5"), 6, "p: 0");
    std::ofstream(dir + "/designs/paper_table1.yaml") << design;
    ExpectRefusedBeforeStarting(dir, "not certified", 3);  // 3: not certified
  }
}

// Issue 35, findings 9 and 10: what would hang or fail deep inside a DDS library is named first.
TEST(BadDeployment, InputsThatOnceHungOrNamedNothingAreRefusedNamingTheKey) {
  // An interface this host does not have: "Cyclone DDS could not create domain 205: Error" before.
  ExpectRefusedBeforeStarting(
      BrokenDeploy("interface", "interface: 127.0.0.1", "interface: 10.77.0.1"),
      "local.yaml:10: network.interface = '10.77.0.1' is no IPv4 address, interface or subnet of "
      "this host (it has ");
  // A peer that is no address: 60 s of no progress before.
  ExpectRefusedBeforeStarting(BrokenDeploy("peer", "peers: [127.0.0.1]", "peers: [999.1.1.1]"),
                              "network.peers[0] = '999.1.1.1' is not an IPv4 address");
  // A parameter file that is a device or a FIFO: it grew to 8 GB, or waited for ever, before.
  ExpectRefusedBeforeStarting(
      BrokenDeploy("zero", "params/reset_controller.yaml", "/dev/zero"),
      "parameter file /dev/zero of reset_controller: is a character device");
  {
    const std::string dir = BrokenDeploy("fifo", "", "");
    fs::remove(dir + "/params/reset_controller.yaml");
    ASSERT_EQ(mkfifo((dir + "/params/reset_controller.yaml").c_str(), 0600), 0);
    ExpectRefusedBeforeStarting(dir, "reset_controller.yaml of reset_controller: is a FIFO");
  }
  {
    const std::string dir = BrokenDeploy("loop", "", "");
    fs::remove(dir + "/params/reset_controller.yaml");
    fs::create_symlink(dir + "/params/reset_controller.yaml",
                       dir + "/params/reset_controller.yaml");
    ExpectRefusedBeforeStarting(dir,
                                "reset_controller.yaml of reset_controller: is a loop of "
                                "symbolic links");  // exit 1 and a filesystem error before
  }
  {
    const std::string dir = BrokenDeploy("laughs", "", "");
    fs::copy_file(CREST_SOURCE_DIR "/tests/fuzz/corpus/billion-laughs.yaml",
                  dir + "/params/plant_emulator.yaml", fs::copy_options::overwrite_existing);
    ExpectRefusedBeforeStarting(dir, "plant_emulator.yaml:6: through its aliases");
  }
}

// Issue 35, finding 8: configurations that each load but do not fit together, or not physics. Each
// ran before (positive feedback to 37.5 mm; an unstable loop; the feedback lost with exit 0; lines
// above Nyquist reported at 10000 Hz with coherence 0; a saturation trip); each is now exit 2
// naming the file, line and key before anything starts.
TEST(BadDeployment, ConfigurationsThatDoNotFitTogetherOrPhysicsAreRefusedNamingFileLineAndKey) {
  const auto with = [](const std::string& name, const std::string& file, const std::string& from,
                       const std::string& to) {
    const std::string dir = BrokenDeploy(name, "", "");
    std::string text = Read(dir + "/params/" + file);
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    std::ofstream(dir + "/params/" + file) << text;
    return dir;
  };
  ExpectRefusedBeforeStarting(
      with("direction", "encoder_acquisition.yaml", "direction: 1", "direction: -1"),
      "params/encoder_acquisition.yaml:4: direction = -1: the emulator");
  ExpectRefusedBeforeStarting(
      with("resolution", "encoder_acquisition.yaml", "resolution_m: 1.0e-8", "resolution_m: 1e-6"),
      "params/encoder_acquisition.yaml:2: resolution_m = 1e-06 differs from the emulator's "
      "encoder_resolution_m 1e-08");
  ExpectRefusedBeforeStarting(
      with("tiny", "encoder_acquisition.yaml", "resolution_m: 1.0e-8", "resolution_m: 1e-320"),
      "encoder_acquisition.yaml:2: resolution_m = 9.999888672e-321 outside [1e-12, "
      "0.01] m a count");
  ExpectRefusedBeforeStarting(
      with("nyquist", "frequency_identifier.yaml", "[20, 50, 100, 200, 500, 1000]",
           "[20, 50, 15000, 25000]"),
      "params/frequency_identifier.yaml:3: frequencies_hz: 15000 Hz is at or above Nyquist (10000 "
      "Hz at 20000 Hz); nothing was started");
  ExpectRefusedBeforeStarting(
      with("amplitude", "frequency_identifier.yaml", "amplitude_m: 1.0e-7", "amplitude_m: 0.5"),
      "params/frequency_identifier.yaml:4: amplitude_m 0.5: at 20 Hz the controller would need");
}

// deploy/hardware.yaml is a template naming drivers crest does not ship: refused, naming the
// parameter file, the device, the devices there are and where to read how to add one.
TEST(BadDeployment, TheHardwareTemplateNamesTheMissingDriver) {
  const auto r = Crest("launch " CREST_SOURCE_DIR "/deploy/hardware.yaml --domain 65");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  for (const char* what :
       {"params/hardware/", "driver: driver library /opt/lab/lib/libstage_io.so does not exist"})
    EXPECT_NE(r.out.find(what), std::string::npos) << "the message should name " << what << ":\n"
                                                   << r.out;
  EXPECT_EQ(r.out.find("configured"), std::string::npos) << "a process started:\n" << r.out;
}

TEST(Interrupt, SigtermStopsEveryProcessCleanlyAndKeepsEverySampleComputed) {
  const std::string dir = crest::test::TempDir("interrupt");
  const std::string record = dir + "/loop.csv";
  // Fast DDS's shared-memory files; other tests' Fast DDS processes may be running meanwhile, so a
  // file left behind is one that appeared during the run and that no process has mapped.
  auto shm_files = [] {
    std::set<std::string> names;
    if (fs::exists("/dev/shm"))
      for (const auto& e : fs::directory_iterator("/dev/shm"))
        if (e.path().filename().string().rfind("fast", 0) == 0)
          names.insert(e.path().filename().string());
    return names;
  };
  auto mapped = [](const std::string& name) {
    for (const auto& p : fs::directory_iterator("/proc")) {
      std::ifstream maps(p.path() / "maps");
      for (std::string line; std::getline(maps, line);)
        if (line.find("/dev/shm/" + name) != std::string::npos) return true;
    }
    return false;
  };
  const std::set<std::string> shm_before = shm_files();
  // The launcher in the background, interrupted once the run is under way.
  const std::string cmd = std::string(CREST_EXECUTABLE) + " launch " + kLocal +
                          " --bus fastdds --domain 66 --duration-s 60 --record " + record +
                          " --run-dir " + dir + " > " + dir +
                          "/out.log 2>&1 & pid=$!; "
                          "for i in $(seq 100); do sleep 0.1; [ -s " +
                          record + ".partial ] && [ $(wc -l < " + record +
                          ".partial) -gt 2000 ] && break; done; "
                          "kill -TERM $pid; wait $pid; echo exit=$?";
  const auto r = crest::test::RunCommand(cmd);
  const std::string log = Read(dir + "/out.log");
  EXPECT_NE(r.out.find("exit=1"), std::string::npos) << r.out << log;
  EXPECT_NE(log.find("interrupted"), std::string::npos) << log;
  for (const char* p : {"emulator", "encoder", "controller", "actuator", "identifier"})
    EXPECT_NE(log.find(std::string("  ") + p + ": exit status 0"), std::string::npos)
        << p << " did not stop cleanly:\n"
        << log;
  const auto lines = Lines(Read(record));
  EXPECT_GT(lines.size(), 2000u);
  // The record up to the interrupt is whole: every line complete and k consecutive.
  for (size_t i = 1; i < lines.size(); ++i)
    ASSERT_EQ(lines[i].substr(0, lines[i].find(',')), std::to_string(i - 1));
  for (const std::string& name : shm_files())
    EXPECT_TRUE(shm_before.count(name) || mapped(name))
        << "Fast DDS shared-memory file left behind: /dev/shm/" << name;
  // Every sample the controller computed is in the record, the last partial block of loop
  // signals included (it is published when the controller stops): its count at the stop, from
  // its process's log line "reset_controller: N samples, ...".
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex("reset_controller: ([0-9]+) samples,"))) << log;
  const uint64_t computed = std::stoull(m[1].str());
  EXPECT_EQ(lines.size() - 1, computed) << "rows of the record against samples computed";
  EXPECT_FALSE(fs::exists(record + ".partial"));  // a requested stop: the record took its name
}

TEST(Interrupt, KillingTheLauncherStopsEveryProcessItStarted) {
  const std::string dir = crest::test::TempDir("kill_launcher");
  const std::string record = dir + "/loop.csv";
  // The launcher in the background, killed with -9 once the run is under way.
  const auto r = crest::test::RunCommand(
      std::string(CREST_EXECUTABLE) + " launch " + kLocal +
      " --domain 140 --duration-s 60 --record " + record + " --run-dir " + dir + " > " + dir +
      "/out.log 2>&1 & pid=$!; for i in $(seq 100); do sleep 0.1; [ -s " + record +
      ".partial ] && [ $(wc -l < " + record + ".partial) -gt 2000 ] && break; done; kill -KILL " +
      "$pid; wait $pid; echo exit=$?; sleep 2; pgrep -f -- '--process [a-z]* --domain 140 ' | wc "
      "-l");
  EXPECT_NE(r.out.find("exit=137"), std::string::npos) << r.out;
  // Every process got SIGTERM from its dead parent and stopped within the 2 s.
  EXPECT_EQ(r.out.substr(r.out.rfind("exit=137") + 9), "0\n") << r.out << Read(dir + "/out.log");
  crest::test::RunCommand(
      "pkill -KILL -f -- '--process [a-z]* --domain 140 '");  // nothing to kill when it passed
}

TEST(Records, AnEarlierRecordOrRunIsNeverOverwrittenWithoutForce) {
  const std::string dir = crest::test::TempDir("no_overwrite");
  const std::string record = dir + "/loop.csv";
  std::ofstream(record) << "precious\n";
  const auto launch = crest::test::Crest("launch " + kLocal + " --domain 141 --record " + record +
                                         " --run-dir " + dir);
  EXPECT_EQ(launch.exit_code, 2) << launch.out;
  EXPECT_NE(launch.out.find("--record " + record +
                            ": a record is already there; it is kept (--force overwrites it)"),
            std::string::npos)
      << launch.out;
  EXPECT_EQ(launch.out.find("configured"), std::string::npos) << "a process started";
  const auto simulate =
      crest::test::Crest("simulate " + kLocal + " --duration-s 0.01 --record " + record);
  EXPECT_EQ(simulate.exit_code, 2) << simulate.out;
  EXPECT_EQ(Read(record), "precious\n");
  std::ofstream(dir + "/launch.json") << "{}\n";
  const auto rerun = crest::test::Crest("launch " + kLocal + " --domain 141 --run-dir " + dir);
  EXPECT_EQ(rerun.exit_code, 2) << rerun.out;
  EXPECT_NE(rerun.out.find("holds an earlier run (launch.json)"), std::string::npos) << rerun.out;
  // With --force the record is replaced, whole.
  const auto forced =
      crest::test::Crest("simulate " + kLocal + " --duration-s 0.01 --force --record " + record);
  ASSERT_EQ(forced.exit_code, 0) << forced.out;
  EXPECT_EQ(Lines(Read(record)).size(), 201u);  // the header and 200 samples at 20 kHz
  EXPECT_FALSE(fs::exists(record + ".partial"));
}

// Issue 35, finding 6: forged loop_signals blocks replaced 5200 rows of the launcher's record,
// committed as loop.csv. The launcher hears only the writer that proved its link before the run
// (the controller's probes): the forged blocks are dropped and counted, the run fails naming them,
// and the record, left .partial, holds the deployment's blocks alone: crest simulate's, byte for
// byte.
TEST(Records, ForgedLoopSignalsNeverReachTheRecordAndTheRunSaysSo) {
  const std::string dir = crest::test::TempDir("records_forged");
  const std::string out =
      AttackedRun(dir, 144, "loop_signals 60000 0.001 500", "1\n", "loop.csv.partial");
  EXPECT_NE(out.find("FAILED: loop_signals: "), std::string::npos) << out;
  EXPECT_NE(out.find(" blocks from writers outside the deployment dropped, 0 stray writers"),
            std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(dir + "/loop.csv"));
}

// Issue 35, finding 6: a record that could not be written (a full disk: /dev/full stands for it)
// fails the run with exit 1 naming the file, which keeps its .partial name; nothing is committed.
TEST(Records, ALoopRecordThatCannotBeWrittenFailsTheRunNamingIt) {
  const std::string dir = crest::test::TempDir("records_full");
  fs::create_symlink("/dev/full", dir + "/loop.csv.partial");
  const auto r =
      crest::test::Crest("launch " + kLocal + " --domain 142 --duration-s 0.2 --record " + dir +
                         "/loop.csv --run-dir " + dir + "/run");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find(dir + "/loop.csv.partial: the record could not be written (a full disk?)"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(dir + "/loop.csv"));
}

}  // namespace

namespace {

// The main job's run (deploy/local.yaml at its full 1.2 s) and its report: identical to crest
// simulate, every line of the stepped sine measured, and on every line that moved the stage by
// more than one encoder count, S and T within 1.5 dB of the describing-function prediction (the
// DF neglects the harmonics the reset makes, which is what is left).
TEST(Report, OfTheMainRunIsIdenticalAndMatchesTheDescribingFunction) {
  const std::string dir = crest::test::TempDir("report_main");
  const auto l = CrestSplit("launch " + kLocal + " --domain 67 --record " + dir +
                            "/loop.csv --run-dir " + dir + " --json --timeout-s 60");
  ASSERT_EQ(l.exit_code, 0) << l.err;
  std::ofstream(dir + "/launch.json") << l.out;
  const auto r = Crest("report " + kLocal + " --run-dir " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(Read(dir + "/report.json"));
  EXPECT_TRUE(j["identical_to_simulate"].get<bool>());
  EXPECT_EQ(j["compared_samples"].get<uint64_t>(), 24000u);
  EXPECT_LT(j["tracking"]["rms_error_nm"].get<double>(), 100.0);
  ASSERT_EQ(j["identification"].size(), 6u) << j.dump(2);
  int compared = 0;
  for (const auto& p : j["identification"]) {
    if (p["below_one_count"].get<bool>()) continue;
    ++compared;
    EXPECT_NEAR(p["s_db"].get<double>(), p["predicted_s_db"].get<double>(), 1.5) << p.dump();
    EXPECT_NEAR(p["t_db"].get<double>(), p["predicted_t_db"].get<double>(), 1.5) << p.dump();
  }
  EXPECT_GE(compared, 5);
  const std::string report = Read(dir + "/report.md");
  EXPECT_NE(report.find("**Identical.**"), std::string::npos);
  EXPECT_NE(report.find("every process exited cleanly"), std::string::npos) << report;
  EXPECT_TRUE(fs::exists(dir + "/tracking.svg"));
  EXPECT_TRUE(fs::exists(dir + "/identification.svg"));
}

}  // namespace
