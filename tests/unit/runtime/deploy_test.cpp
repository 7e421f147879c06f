// Deploy files: what loads, what is refused (with the file, line and key in the message), bus
// overrides, and how topics are routed between the in-process and the DDS bus.
#include "runtime/deploy.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <utility>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "runtime/latency_histogram.hpp"
#include "support/run_command.hpp"

namespace crest::runtime {
namespace {

namespace fs = std::filesystem;

const std::string kParams = CREST_SOURCE_DIR "/deploy/params/";

std::string Header() {
  return "name: t\nmode: lockstep\nsample_rate_hz: 20000\nduration_s: 0.5\ndomain_id: "
         "3\nqos_dir: " CREST_SOURCE_DIR "/deploy/qos\n";
}
std::string AllParams() {
  std::string s = "components:\n";
  for (const std::string& k : components::CrestCatalog().Kinds())
    s += "  " + k + ": " + kParams + k + ".yaml\n";
  return s;
}
std::string Processes(const std::string& body) { return "hosts:\n  h:\n    processes:\n" + body; }
const std::string kFive =
    "      emulator: { bus: cyclonedds, components: [plant_emulator] }\n"
    "      encoder: { bus: cyclonedds, components: [encoder_acquisition] }\n"
    "      controller: { bus: fastdds, components: [reset_controller] }\n"
    "      actuator: { bus: cyclonedds, components: [actuator_output] }\n"
    "      identifier: { bus: cyclonedds, components: [frequency_identifier] }\n";

std::string WriteDeploy(const std::string& name, const std::string& text) {
  const std::string path = test::TempDir("deploy_" + name) + "/deploy.yaml";
  std::ofstream(path) << text;
  return path;
}

// The InvalidSpec message of loading text, or "" when it loads.
std::string LoadError(const std::string& name, const std::string& text) {
  try {
    LoadDeploy(WriteDeploy(name, text), components::CrestCatalog());
  } catch (const InvalidSpec& e) {
    return e.what();
  }
  return "";
}

TEST(Deploy, TheLocalDeploymentLoads) {
  const DeploySpec d =
      LoadDeploy(CREST_SOURCE_DIR "/deploy/local.yaml", components::CrestCatalog());
  EXPECT_EQ(d.mode, transport::Mode::kLockstep);
  EXPECT_EQ(d.sample_rate_hz, 20000.0);
  ASSERT_EQ(d.hosts.size(), 1u);
  EXPECT_EQ(d.hosts[0].processes.size(), 5u);
  EXPECT_EQ(d.Components().size(), 5u);
  EXPECT_EQ(d.Samples(1.2), 24000u);
  for (const std::string& k : components::CrestCatalog().Kinds()) {
    ASSERT_NE(d.ProcessOf(k), nullptr) << k;
    EXPECT_TRUE(std::filesystem::exists(d.params.at(k))) << k;
  }
}

TEST(Deploy, TheHardwareDeploymentHasNoEmulator) {
  const DeploySpec d =
      LoadDeploy(CREST_SOURCE_DIR "/deploy/hardware.yaml", components::CrestCatalog());
  EXPECT_EQ(d.ProcessOf("plant_emulator"), nullptr);
  EXPECT_NE(d.ProcessOf("reset_controller"), nullptr);
}

// The tuned-host profile: the whole loop in one process, SCHED_FIFO, memory locked, spinning.
TEST(Deploy, TheRealtimeHostProfileComposesTheLoopAtFifoPriority) {
  const DeploySpec d =
      LoadDeploy(CREST_SOURCE_DIR "/deploy/rt-host.yaml", components::CrestCatalog());
  EXPECT_EQ(d.mode, transport::Mode::kRealtime);
  EXPECT_EQ(d.sample_rate_hz, 20000.0);
  EXPECT_EQ(d.realtime.priority, 80);
  EXPECT_TRUE(d.realtime.lock_memory);
  EXPECT_EQ(d.realtime.spin_us, 10.0);
  EXPECT_EQ(d.ProcessOf("plant_emulator"), d.ProcessOf("actuator_output"));
  EXPECT_EQ(d.ProcessOf("encoder_acquisition"), d.ProcessOf("reset_controller"));
}

TEST(Deploy, NumbersAndNamesOutsideTheirRangesAreRefused) {
  const std::string body = Processes(kFive) + AllParams();
  auto with = [&](const std::string& from, const std::string& to) {
    std::string h = Header();
    h.replace(h.find(from), from.size(), to);
    return h + body;
  };
  std::string e = LoadError("long_run", with("duration_s: 0.5", "duration_s: 1e12"));
  EXPECT_NE(e.find("duration_s = 1e+12 must be in (0, 86400] s"), std::string::npos) << e;
  e = LoadError("fast", with("sample_rate_hz: 20000", "sample_rate_hz: 1e9"));
  EXPECT_NE(e.find("sample_rate_hz = 1000000000 must be in (0, 200000]"), std::string::npos) << e;
  // A 70 kB partition crashed inside libddsc; now it never reaches it.
  e = LoadError("partition", Header() + "partition: " + std::string(70000, 'p') + "\n" + body);
  EXPECT_NE(e.find("partition = 'pppp"), std::string::npos) << e;
  EXPECT_NE(e.find("(70000 characters) must be 1 to 64 letters"), std::string::npos) << e;
  e = LoadError("partition_chars", Header() + "partition: \"a b\"\n" + body);
  EXPECT_NE(e.find("partition = 'a b'"), std::string::npos) << e;
  std::string five = kFive;
  five.replace(five.find("emulator:"), 9, "\"emu lator\":");
  e = LoadError("process_name", Header() + Processes(five) + AllParams());
  EXPECT_NE(e.find("emu lator"), std::string::npos) << e;
  // Duplicate keys: mode lockstep then realtime used to run lockstep.
  e = LoadError("duplicate", Header() + "mode: realtime\n" + body);
  EXPECT_NE(e.find("key mode appears twice (lines 2 and 7)"), std::string::npos) << e;
}

TEST(Deploy, BadFilesAreRefusedNamingWhatIsWrong) {
  const std::string ok = Header() + Processes(kFive) + AllParams();
  EXPECT_EQ(LoadError("ok", ok), "");

  std::string e = LoadError(
      "unknown_component",
      Header() + Processes(kFive + "      x: { bus: fastdds, components: [laser_tracker] }\n") +
          AllParams());
  EXPECT_NE(e.find("laser_tracker"), std::string::npos) << e;

  e = LoadError(
      "twice",
      Header() +
          Processes(kFive + "      again: { bus: fastdds, components: [reset_controller] }\n") +
          AllParams());
  EXPECT_NE(e.find("reset_controller"), std::string::npos) << e;
  EXPECT_NE(e.find("again"), std::string::npos) << e;

  std::string params = AllParams();
  params.replace(params.find("actuator_output.yaml"), 20, "actuator_outptu.yaml");
  e = LoadError("missing_params", Header() + Processes(kFive) + params);
  EXPECT_NE(e.find("actuator_outptu.yaml"), std::string::npos) << e;

  e = LoadError("unknown_key", Header() + "sample_rate: 20000\n" + Processes(kFive) + AllParams());
  EXPECT_NE(e.find("sample_rate"), std::string::npos) << e;
  EXPECT_NE(e.find("deploy.yaml:"), std::string::npos) << e;

  e = LoadError(
      "bad_bus",
      Header() + Processes(kFive + "      x: { bus: zeromq, components: [] }\n") + AllParams());
  EXPECT_NE(e.find("zeromq"), std::string::npos) << e;

  e = LoadError("bad_mode", "mode: warp\n" + Header().substr(Header().find("sample_rate_hz")) +
                                Processes(kFive) + AllParams());
  EXPECT_NE(e.find("warp"), std::string::npos) << e;

  e = LoadError("no_params", Header() + Processes(kFive));
  EXPECT_NE(e.find("components"), std::string::npos) << e;

  // A memory bus cannot reach a peer in another process.
  std::string split = kFive;
  split.replace(split.find("controller: { bus: fastdds"), 27, "controller: { bus: memory ");
  e = LoadError("memory_split", Header() + Processes(split) + AllParams());
  EXPECT_NE(e.find("memory"), std::string::npos) << e;

  // In lockstep the emulator cannot share a process with the actuator (the drive command would
  // re-enter its step); in realtime it can (deploy/composed-all.yaml).
  const std::string together =
      "      loop: { bus: cyclonedds, components: [plant_emulator, encoder_acquisition, "
      "reset_controller, actuator_output] }\n"
      "      identifier: { bus: cyclonedds, components: [frequency_identifier] }\n";
  const DeploySpec lockstep_together =
      LoadDeploy(WriteDeploy("lockstep_together", Header() + Processes(together) + AllParams()),
                 components::CrestCatalog());
  try {
    CheckRunnable(lockstep_together);
    ADD_FAILURE() << "ran";
  } catch (const InvalidSpec& x) {
    EXPECT_NE(
        std::string(x.what()).find("plant_emulator and actuator_output cannot share a process"),
        std::string::npos)
        << x.what();
  }
  std::string realtime = Header();
  realtime.replace(realtime.find("lockstep"), 8, "realtime");
  EXPECT_NO_THROW(CheckRunnable(
      LoadDeploy(WriteDeploy("realtime_together", realtime + Processes(together) + AllParams()),
                 components::CrestCatalog())));
  // The realtime options.
  e = LoadError("bad_priority",
                realtime + "realtime: { priority: 120 }\n" + Processes(kFive) + AllParams());
  EXPECT_NE(e.find("realtime.priority"), std::string::npos) << e;
  EXPECT_EQ(LoadDeploy(CREST_SOURCE_DIR "/deploy/composed.yaml", components::CrestCatalog())
                .realtime.priority,
            80);
  EXPECT_TRUE(LoadDeploy(CREST_SOURCE_DIR "/deploy/composed-all.yaml", components::CrestCatalog())
                  .realtime.lock_memory);
  // The shipped realtime example asks for SCHED_FIFO (the launcher warns where it is refused).
  EXPECT_EQ(LoadDeploy(CREST_SOURCE_DIR "/deploy/local-realtime.yaml", components::CrestCatalog())
                .realtime.priority,
            80);
  // The CPU set of the loop's threads: whole CPU numbers, each once.
  const DeploySpec pinned =
      LoadDeploy(WriteDeploy("cpus", realtime + "realtime: { priority: 5, cpus: [1, 0] }\n" +
                                         Processes(kFive) + AllParams()),
                 components::CrestCatalog());
  EXPECT_EQ(pinned.realtime.cpus, (std::vector<int>{1, 0}));
  EXPECT_TRUE(LoadDeploy(CREST_SOURCE_DIR "/deploy/local-realtime.yaml", components::CrestCatalog())
                  .realtime.cpus.empty());
  for (const auto& [cpus, message] : std::vector<std::pair<std::string, std::string>>{
           {"[1.5]", "realtime.cpus: 1.5 is not a CPU number 0..1023"},
           {"[-1]", "realtime.cpus: -1 is not a CPU number 0..1023"},
           {"[.nan]", "realtime.cpus[0] = .nan is not a finite number"},
           {"[2, 2]", "realtime.cpus: 2 is given twice"},
           {"[5000]", "realtime.cpus: 5000 is not a CPU number"}}) {
    e = LoadError("bad_cpus",
                  realtime + "realtime: { cpus: " + cpus + " }\n" + Processes(kFive) + AllParams());
    EXPECT_NE(e.find(message), std::string::npos) << cpus << ": " << e;
    EXPECT_NE(e.find("deploy.yaml:"), std::string::npos) << "file and line: " << e;
  }

  EXPECT_NE(LoadError("not_yaml", "hosts: [unclosed\n"), "");
  EXPECT_NE(LoadError("nan_rate", "sample_rate_hz: .nan\n" +
                                      Header().substr(Header().find("duration_s")) +
                                      Processes(kFive) + AllParams()),
            "");
}

// Issue 35, findings 9 and 10: an address that cannot be one is refused at load, naming the key,
// rather than handed to Cyclone DDS (which spent 60 s resolving 999.1.1.1) or Fast DDS.
TEST(Deploy, NetworkAddressesAreCheckedAtLoadNamingTheKeyAndLine) {
  const std::string base = Header() + Processes(kFive) + AllParams();
  std::string e = LoadError("peer", "network: { peers: [127.0.0.1, 999.1.1.1] }\n" + base);
  EXPECT_NE(e.find("deploy.yaml:1: network.peers[1] = '999.1.1.1' is not an IPv4 address"),
            std::string::npos)
      << e;
  e = LoadError("peer_name", "network: { peers: [stage-host] }\n" + base);
  EXPECT_NE(e.find("network.peers[0] = 'stage-host' is not an IPv4 address"), std::string::npos)
      << e;
  e = LoadError("interface", "network:\n  interface: 10.0.0.300\n" + base);
  EXPECT_NE(e.find("deploy.yaml:2: network.interface = '10.0.0.300' is neither an IPv4 address"),
            std::string::npos)
      << e;
  e = LoadError("subnet", "network:\n  interface: 10.0.0.0/33\n" + base);
  EXPECT_NE(e.find("network.interface = '10.0.0.0/33' is neither an IPv4 address, an interface "
                   "name nor a subnet"),
            std::string::npos)
      << e;
  e = LoadError("interface_spaces", "network: { interface: 'eth 0' }\n" + base);
  EXPECT_NE(e.find("network.interface = 'eth 0' is neither"), std::string::npos) << e;
  // A host's own network map is named as such.
  std::string host = base;
  host.replace(host.find("  h:\n"), 5, "  h:\n    network: { interface: '1.2.3' }\n");
  e = LoadError("host_interface", host);
  EXPECT_NE(e.find("hosts.h.network.interface = '1.2.3' is neither"), std::string::npos) << e;
  // Names and addresses an interface may have load (whether this host has them is the launcher's
  // check: another host's interface is no error here).
  for (const char* ok :
       {"lo", "eth0", "enp0s31f6", "veth-stage", "br0.100", "10.9.9.9", "192.168.10.0/24"})
    EXPECT_EQ(LoadError("ok_interface", std::string("network: { interface: ") + ok + " }\n" + base),
              "")
        << ok;
}

TEST(Deploy, AParameterFileThatIsNoRegularFileIsRefusedAtLoadNamingTheKey) {
  const std::string dir = test::TempDir("deploy_special_files");
  fs::create_symlink(dir + "/l2.yaml", dir + "/l1.yaml");
  fs::create_symlink(dir + "/l1.yaml", dir + "/l2.yaml");
  for (const auto& [file, why] : std::vector<std::pair<std::string, std::string>>{
           {"/dev/zero", "is a character device; crest reads regular files only"},
           {dir + "/l1.yaml", "is a loop of symbolic links"},
           {dir, "is a folder; crest reads regular files only"}}) {
    std::string params = AllParams();
    const std::string from = kParams + "reset_controller.yaml";
    params.replace(params.find(from), from.size(), file);
    const std::string e = LoadError("special", Header() + Processes(kFive) + params);
    EXPECT_NE(e.find("parameter file " + file + " of reset_controller: " + why), std::string::npos)
        << e;
    // The same through --params, before any process starts.
    DeploySpec spec =
        LoadDeploy(WriteDeploy("special_ok", Header() + Processes(kFive) + AllParams()),
                   components::CrestCatalog());
    try {
      OverrideParams(spec, "reset_controller=" + file);
      ADD_FAILURE() << file << " accepted by --params";
    } catch (const InvalidSpec& ex) {
      EXPECT_EQ(std::string(ex.what()), "--params reset_controller=" + file + ": " + why);
    }
  }
}

TEST(Deploy, BusOverrides) {
  DeploySpec d = LoadDeploy(CREST_SOURCE_DIR "/deploy/local.yaml", components::CrestCatalog());
  OverrideBuses(d, "fastdds");
  for (const auto& p : d.hosts[0].processes) EXPECT_EQ(p.bus, "fastdds");
  OverrideBuses(d, "controller=cyclonedds,actuator=cyclonedds");
  EXPECT_EQ(d.ProcessOf("reset_controller")->bus, "cyclonedds");
  EXPECT_EQ(d.ProcessOf("plant_emulator")->bus, "fastdds");
  EXPECT_THROW(OverrideBuses(d, "nosuch=fastdds"), InvalidSpec);
  EXPECT_THROW(OverrideBuses(d, "controller=zeromq"), InvalidSpec);
}

TEST(Deploy, TopicsStayInTheProcessWhenEveryPeerIsThere) {
  const std::string composed =
      "      stage: { bus: cyclonedds, components: [encoder_acquisition, reset_controller, "
      "actuator_output] }\n"
      "      emulator: { bus: cyclonedds, components: [plant_emulator] }\n"
      "      identifier: { bus: fastdds, components: [frequency_identifier] }\n";
  const DeploySpec d =
      LoadDeploy(WriteDeploy("composed", Header() + Processes(composed) + AllParams()),
                 components::CrestCatalog());
  const ProcessSpec& stage = *d.ProcessOf("reset_controller");
  const Route position = RouteOf(d, stage, "position");
  EXPECT_TRUE(position.local);
  EXPECT_FALSE(position.external);
  EXPECT_TRUE(RouteOf(d, stage, "encoder_counts").external);  // from the emulator's process
  EXPECT_TRUE(RouteOf(d, stage, "loop_signals").external);    // the identifier and the launcher
  EXPECT_TRUE(RouteOf(d, *d.ProcessOf("plant_emulator"), "drive_command").external);
}

TEST(LatencyHistogram, QuantilesWithinOneBucket) {
  LatencyHistogram h;
  for (int i = 1; i <= 1000; ++i) h.Add(int64_t{i} * 1000);  // 1 .. 1000 us, uniform
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_EQ(h.max_ns(), 1000000);
  EXPECT_NEAR(h.mean_us(), 500.5, 1e-9);
  for (double q : {0.5, 0.9, 0.99}) {
    const double got = h.QuantileUs(q), want = 1000.0 * q;
    EXPECT_GE(got, want) << q;
    EXPECT_LE(got, want * 1.125 + 1e-9) << q;
  }
  EXPECT_EQ(h.QuantileUs(1.0), 1000.0);  // capped at the largest value seen
  LatencyHistogram empty;
  EXPECT_EQ(empty.QuantileUs(0.5), 0.0);
  // The summary the processes log reads back to its figures (to the 0.1 us it prints).
  LatencyHistogram::Quantiles q;
  ASSERT_TRUE(LatencyHistogram::ParseSummary(h.Summary().c_str(), q)) << h.Summary();
  EXPECT_EQ(q.n, 1000u);
  EXPECT_NEAR(q.p50_us, h.QuantileUs(0.5), 0.05);
  EXPECT_NEAR(q.p99_us, h.QuantileUs(0.99), 0.05);
  EXPECT_NEAR(q.p999_us, h.QuantileUs(0.999), 0.05);
  EXPECT_EQ(q.max_us, 1000.0);
  EXPECT_FALSE(LatencyHistogram::ParseSummary("n 12, median 3 us", q));
  EXPECT_FALSE(LatencyHistogram::ParseSummary(
      "lateness n 1, median 1 us, p99 1 us, p99.9 1 us, max 1 us", q));
}

TEST(DeploySpec, ARateOverrideIsCheckedAsTheFilesRateIs) {
  DeploySpec d =
      LoadDeploy(CREST_SOURCE_DIR "/deploy/local-realtime.yaml", components::CrestCatalog());
  OverrideRate(d, 0.0);
  EXPECT_EQ(d.sample_rate_hz, 4000.0);
  OverrideRate(d, 10000.0);
  EXPECT_EQ(d.sample_rate_hz, 10000.0);
  EXPECT_EQ(d.Samples(1.0), 10000u);
  for (const double bad : {-1.0, 1e9, std::nan("")}) {
    try {
      OverrideRate(d, bad);
      ADD_FAILURE() << bad;
    } catch (const InvalidSpec& e) {
      EXPECT_NE(std::string(e.what()).find("--rate-hz"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("must be in (0, "), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(d.sample_rate_hz, 10000.0);  // a refused one changes nothing
  d.realtime.spin_us = 30.0;
  EXPECT_THROW(OverrideRate(d, 40000.0), InvalidSpec);  // a period of 25 us, shorter than the spin
}

}  // namespace
}  // namespace crest::runtime
