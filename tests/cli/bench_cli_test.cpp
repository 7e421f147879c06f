// crest bench transport runs and reports every field (its figures are benchmarks, not checked
// here), against both floors of the same run: the raw UDP socket and Cyclone's own ddsperf.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

TEST(CrestBenchTransport, ReportsEveryPathWithRatiosToTheUdpAndDdsperfFloors) {
  const auto r = crest::test::Crest(
      "bench transport --backends udp,ddsperf,memory,cyclonedds --samples 200 --warmup 20 "
      "--domain 180 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  ASSERT_EQ(j["results"].size(), 4u);
  EXPECT_TRUE(j["load_average"].is_string());
  for (const auto& p : j["results"]) {
    for (const char* key : {"median_us", "p99_us", "max_us", "ratio_median_udp", "ratio_p99_udp",
                            "ratio_median_ddsperf", "ratio_p99_ddsperf", "round_trips"})
      EXPECT_TRUE(p[key].is_number()) << p["path"] << " " << key;
    EXPECT_LE(p["median_us"].get<double>(), p["p99_us"].get<double>());
    EXPECT_LE(p["p99_us"].get<double>(), p["max_us"].get<double>());
  }
  EXPECT_EQ(j["results"][0]["ratio_median_udp"].get<double>(), 1.0);
  EXPECT_EQ(j["results"][1]["ratio_median_ddsperf"].get<double>(), 1.0);
  // ddsperf prints neither a p99.9 nor lost round trips: null, not a made-up number.
  EXPECT_TRUE(j["results"][1]["p999_us"].is_null());
  EXPECT_TRUE(j["results"][1]["lost"].is_null());
  EXPECT_GT(j["results"][1]["round_trips"].get<int>(), 1000) << "a second of ping-pong at least";
  EXPECT_TRUE(j["results"][3]["p999_us"].is_number());
  EXPECT_EQ(j["results"][3]["lost"].get<int>(), 0);
  EXPECT_EQ(crest::test::Crest("bench transport --backends carrier-pigeon").exit_code, 2);
}

}  // namespace

namespace {

// crest bench realtime: a realtime deployment beside its raw-UDP floor loop and cyclictest, at
// the same rate, with the ratios computed from the figures printed (the figures themselves are
// the host's: not checked).
TEST(CrestBenchRealtime, ReportsTheDeploymentItsUdpFloorAndCyclictestWithTheirRatios) {
  // Watchdogs and deadlines of 2000 periods: a run that other tests starve of CPU is not tripped
  // (its figures would stop at the trip).
  const std::string dir = crest::test::TempDir("bench_realtime");
  const std::string deploy = crest::test::TolerantRealtime(dir);
  const crest::test::ScopedEnv state("CREST_STATE_DIR",
                                     dir);  // what it keeps for crest launch, kept here
  const auto r = crest::test::CrestSplit("bench realtime " + deploy +
                                         " --rates 3000 --seconds 1 --domain 184 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_TRUE(j["load_average_before"].is_string());
  EXPECT_EQ(j["latency_budget_samples"].get<int>(), 2);
  EXPECT_EQ(j["floor_processes"], "emulator,encoder,controller,actuator,identifier");
  ASSERT_EQ(j["rates"].size(), 1u);
  const auto& at = j["rates"][0];
  EXPECT_EQ(at["rate_hz"].get<double>(), 3000.0);
  ASSERT_EQ(at["runs"].size(), 2u);
  SCOPED_TRACE(at.dump(2));
  const auto& crest = at["runs"][0];
  const auto& floor = at["runs"][1];
  EXPECT_EQ(crest["path"], "cyclonedds");
  EXPECT_EQ(floor["path"], "udp floor");
  // The stage ticks once a sample (the first has no command to wait for: 2999 of 3000), the floor
  // once a period, cyclictest about once a period of its 1 s (-D counts whole seconds; -i 333 us:
  // 3003). cyclictest counts its wake-ups, not the periods a late one slept past: a loaded host
  // gives fewer (2918 in a fresh-clone CI, 17 wake-ups up to 2.9 ms late), never more.
  EXPECT_EQ(crest["periods"].get<int>(), 2999) << crest.dump(2);
  EXPECT_EQ(floor["periods"].get<int>(), 3000) << floor.dump(2);
  const auto& host = at["cyclictest"];
  EXPECT_LE(host["periods"].get<double>(), 3003.0 + 60.0) << host.dump(2);
  EXPECT_GE(host["periods"].get<double>(), 0.9 * 3003.0) << host.dump(2);
  for (const auto* f : {&crest, &floor, &host}) {
    const auto& l = (*f)["lateness"];
    EXPECT_LE(l["p50_us"].get<double>(), l["p99_us"].get<double>()) << f->dump(2);
    EXPECT_LE(l["p99_us"].get<double>(), l["max_us"].get<double>()) << f->dump(2);
    EXPECT_LE((*f)["missed_wakeups"].get<double>(), (*f)["periods"].get<double>());
  }
  for (const auto* f : {&crest, &floor}) {
    EXPECT_GT((*f)["cpu_us_per_sample"].get<double>(), 0.0) << f->dump(2);
    EXPECT_GT((*f)["encoder_to_drive"]["n"].get<int>(), 2900) << f->dump(2);
    EXPECT_LE((*f)["deadline_misses"].get<double>(), (*f)["periods"].get<double>());
  }
  EXPECT_GE(crest["cpu_us_per_sample_with_startup"].get<double>(),
            crest["cpu_us_per_sample"].get<double>());
  EXPECT_DOUBLE_EQ(
      crest["cpu_ratio_to_floor"].get<double>(),
      crest["cpu_us_per_sample"].get<double>() / floor["cpu_us_per_sample"].get<double>());
  EXPECT_DOUBLE_EQ(
      crest["lateness_p99_ratio_to_cyclictest"].get<double>(),
      crest["lateness"]["p99_us"].get<double>() / host["lateness"]["p99_us"].get<double>());
  // Where the CPU goes: crest's threads by process add up to its CPU a sample (the two are
  // measured over nearly the same span; start-up CPU counted in would double it), each process's
  // first thread is there, and the emulator's rate loop wakes about once a period.
  double threads_sum = 0.0;
  std::map<std::string, std::set<std::string>> threads_of;
  for (const auto& t : crest["cpu_by_thread"]) {
    threads_sum += t["cpu_us_per_sample"].get<double>();
    threads_of[t["process"].get<std::string>()].insert(t["thread"].get<std::string>());
    if (t["process"] == "emulator" && t["thread"] == "rate loop") {
      EXPECT_GT(t["switches_per_sample"].get<double>(), 0.25) << t.dump();
    }
  }
  EXPECT_NEAR(threads_sum / crest["cpu_us_per_sample"].get<double>(), 1.0, 0.4);
  ASSERT_EQ(threads_of.size(), 5u);
  for (const auto& [process, threads] : threads_of) EXPECT_EQ(threads.count("main"), 1u) << process;
  EXPECT_EQ(threads_of["emulator"].count("rate loop"), 1u);
  EXPECT_EQ(threads_of["emulator"].count("recvUC"), 1u) << "Cyclone's receive thread";
  // What this host needs of the deployment's timing, from the tail just measured
  // (runtime::TimingNeedOf, by hand here), kept in the state folder for crest launch.
  const double period_us = 1e6 / 3000.0;
  const auto& l = crest["lateness"];
  const auto& e2d = crest["encoder_to_drive"];
  const auto& need = crest["timing_need"];
  EXPECT_EQ(
      need["latency_budget_samples"].get<int>(),
      std::max(1, static_cast<int>(std::ceil(
                      (l["p999_us"].get<double>() + e2d["p999_us"].get<double>()) / period_us))));
  const double stall = l["max_us"].get<double>() + e2d["max_us"].get<double>();
  EXPECT_DOUBLE_EQ(need["stall_us"].get<double>(), stall);
  EXPECT_EQ(need["deadline_periods"].get<int>(),
            std::max(10, static_cast<int>(std::ceil(2.0 * stall / period_us))));
  EXPECT_EQ(need["watchdog_periods"], need["deadline_periods"]);
  const auto kept = nlohmann::json::parse(crest::test::Text(dir + "/host-timing.json"));
  EXPECT_EQ(kept["local-realtime"]["3000"]["cyclonedds"]["deadline_periods"],
            need["deadline_periods"])
      << kept.dump(2);
  // The floor's by process: its CPU, from the same wait4 figures.
  double floor_sum = 0.0;
  for (const auto& p : floor["cpu_by_thread"]) floor_sum += p["cpu_us_per_sample"].get<double>();
  EXPECT_EQ(floor["cpu_by_thread"].size(), 5u);
  EXPECT_NEAR(floor_sum, floor["cpu_us_per_sample"].get<double>(),
              1e-3 * floor["cpu_us_per_sample"].get<double>());
}

// crest launch warns, before the run, about a deployment whose timing is shorter than what crest
// bench realtime measured this host to need (a host-timing.json written here: 5000 periods and 3
// samples at 4 kHz), and keeps the warnings in its summary.
TEST(CrestLaunch, WarnsWhenTheWatchdogIsShorterThanThisHostNeeds) {
  const std::string dir = crest::test::TempDir("host_timing_warning");
  const std::string deploy = crest::test::TolerantRealtime(dir);
  std::ofstream(dir + "/host-timing.json")
      << R"({"local-realtime": {"4000": {"fastdds": {"latency_budget_samples": 3,
         "deadline_periods": 5000, "stall_us": 620000, "seconds": 10}}}})";
  const crest::test::ScopedEnv state("CREST_STATE_DIR", dir);
  const auto r = crest::test::CrestSplit("launch " + deploy +
                                         " --domain 185 --duration-s 0.1 --json --run-dir " + dir);
  const std::string expected[] = {
      "crest launch: warning: deadline_periods = 2000 is shorter than the 5000 periods "
      "local-realtime needs at 4000 Hz on this host (crest bench realtime, 10 s on fastdds, "
      "longest stall 620.00 ms): a stall like it trips the stage",
      "crest launch: warning: the actuator's watchdog_periods = 2000 is shorter than the 5000",
      "crest launch: warning: latency_budget_samples = 2 is below the 3 samples its commands need"};
  for (const std::string& w : expected) EXPECT_NE(r.err.find(w), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out << r.err;
  EXPECT_GE(j["warnings"].size(), 3u) << j["warnings"];  // and one for a priority refused here
}

TEST(CrestBenchRealtime, BadArgumentsAreNamedAndNothingRuns) {
  const std::string deploy = " " CREST_SOURCE_DIR "/deploy/local-realtime.yaml";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--rates 0", "--rates: 0 is outside (0, 200000]"},
      {"--rates 3000,nan", "--rates"},
      {"--rates 3e6", "--rates: 3e6 is outside (0, 200000]"},
      // At 2 kHz the example's two samples of budget are 1 ms: its 50 Hz crossover is out of reach
      // (checked for every rate before any runs).
      {"--rates 3000,2000",
       "realtime_4khz.yaml:11: design.crossover_hz = 50 is out of reach: a phase margin of 50 deg "
       "there needs nu* = "},
      {"--buses zeromq", "--buses zeromq must be cyclonedds or fastdds"},
      {"--domain 230 --rates 3000,4000,5000,6000", "--domain 230: 4 runs need domains up to 233"},
      {"--seconds -1", "--seconds"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = crest::test::Crest("bench realtime" + deploy + " " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << args << "\n" << r.out;
    EXPECT_EQ(r.out.find("measuring"), std::string::npos) << args << ": something ran";
  }
  const auto lockstep = crest::test::Crest("bench realtime " CREST_SOURCE_DIR "/deploy/local.yaml");
  EXPECT_EQ(lockstep.exit_code, 2);
  EXPECT_NE(lockstep.out.find("mode is lockstep"), std::string::npos) << lockstep.out;
}

}  // namespace

namespace {

// crest-udp-floor --lockstep-ahead: every sample through the five processes and back, no clock.
TEST(CrestUdpFloor, LockstepPassesEverySampleAndReportsItsRate) {
  const std::string floor = CREST_BINARY_DIR "/tools/crest-udp-floor";
  const auto r =
      crest::test::RunCommandSplit(floor + " --rate-hz 20000 --seconds 0.1 --lockstep-ahead 6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_EQ(j["lockstep_ahead"].get<int>(), 6);
  EXPECT_EQ(j["periods"].get<int>(), 2000);
  EXPECT_EQ(j["round_trip"]["n"].get<int>(), 2000) << "each sample's command came back once";
  EXPECT_GT(j["wall_s"].get<double>(), 0.0);
  // Samples over wall time (wall_s is printed to the microsecond, the rate to 0.1/s).
  EXPECT_NEAR(j["samples_per_s"].get<double>() * j["wall_s"].get<double>(), 2000.0, 0.1);
  EXPECT_GT(j["cpu_us_per_sample"].get<double>(), 0.0);
  for (const char* bad : {"0", "2.5", "513", "six"}) {
    const auto b =
        crest::test::RunCommand(floor + " --rate-hz 20000 --seconds 0.1 --lockstep-ahead " + bad);
    EXPECT_EQ(b.exit_code, 2) << bad;
    EXPECT_NE(b.out.find("--lockstep-ahead"), std::string::npos) << b.out;
  }
}

// crest-udp-floor --receive-thread 1: the emulator's drive commands taken by a second thread
// blocked in recv (as a middleware's receive thread takes them) instead of drained at each tick:
// every command still arrives once and the stop still ends every process.
TEST(CrestUdpFloor, AReceiveThreadTakesEveryCommand) {
  const std::string floor = CREST_BINARY_DIR "/tools/crest-udp-floor";
  for (const char* mode : {"0", "1"}) {
    const auto r = crest::test::RunCommandSplit(
        floor + " --rate-hz 2000 --seconds 0.5 --receive-thread " + mode);
    ASSERT_EQ(r.exit_code, 0) << mode << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out, nullptr, false);
    ASSERT_TRUE(j.is_object()) << r.out;
    EXPECT_EQ(j["receive_thread"].get<bool>(), std::string(mode) == "1");
    EXPECT_EQ(j["periods"].get<int>(), 1000);
    // The counts of sample 0 and of each of the 1000 ticks' next samples, each answered once.
    EXPECT_EQ(j["encoder_to_drive"]["n"].get<int>(), 1001) << mode;
  }
  const auto bad =
      crest::test::RunCommand(floor + " --rate-hz 2000 --seconds 0.1 --receive-thread 2");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.out.find("--receive-thread"), std::string::npos) << bad.out;
}

// crest bench lockstep: the deployment beside the floor of the same lockstep, with as many
// samples in flight as the emulator keeps (the paper's 250 us delay at 20 kHz: 5, budget 0, + 1).
TEST(CrestBenchLockstep, ReportsTheFloorAndEachBusAsAFractionOfIt) {
  const auto r = crest::test::CrestSplit("bench lockstep --deploy " CREST_SOURCE_DIR
                                         "/deploy/local.yaml --runs 1 --buses cyclonedds "
                                         "--domain 226 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  SCOPED_TRACE(j.dump(2));
  EXPECT_EQ(j["udp_floor"]["in_flight"].get<int>(), 6);
  EXPECT_EQ(j["udp_floor"]["processes"], "emulator,encoder,controller,actuator,identifier");
  const double floor = j["udp_floor"]["samples_per_s"].get<double>();
  EXPECT_GT(floor, 0.0);
  ASSERT_EQ(j["distributed"].size(), 1u);
  const auto& d = j["distributed"][0];
  EXPECT_DOUBLE_EQ(d["fraction_of_floor"].get<double>(),
                   d["running_samples_per_s"].get<double>() / floor);
  EXPECT_GT(j["simulate"]["samples_per_s"].get<double>(), 0.0);
  const auto no_floor = crest::test::CrestSplit("bench lockstep --deploy " CREST_SOURCE_DIR
                                                "/deploy/local.yaml --runs 1 --buses cyclonedds "
                                                "--domain 227 --no-floor --json");
  ASSERT_EQ(no_floor.exit_code, 0) << no_floor.err;
  const auto n = nlohmann::json::parse(no_floor.out, nullptr, false);
  EXPECT_FALSE(n.contains("udp_floor"));
  EXPECT_FALSE(n["distributed"][0].contains("fraction_of_floor"));
}

}  // namespace
