// crest bench transport runs and reports every field (its figures are benchmarks, not checked
// here), against both floors of the same run: the raw UDP socket and Cyclone's own ddsperf.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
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
  const std::string deploy = crest::test::TolerantRealtime(crest::test::TempDir("bench_realtime"));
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
  // once a period, cyclictest once a period of its 1 s (-D counts whole seconds; -i 333 us).
  EXPECT_EQ(crest["periods"].get<int>(), 2999) << crest.dump(2);
  EXPECT_EQ(floor["periods"].get<int>(), 3000) << floor.dump(2);
  const auto& host = at["cyclictest"];
  EXPECT_NEAR(host["periods"].get<double>(), 3003.0, 60.0) << host.dump(2);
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
}

TEST(CrestBenchRealtime, BadArgumentsAreNamedAndNothingRuns) {
  const std::string deploy = " " CREST_SOURCE_DIR "/deploy/local-realtime.yaml";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--rates 0", "--rates: 0 is outside (0, 200000]"},
      {"--rates 3000,nan", "--rates"},
      {"--rates 3e6", "--rates: 3e6 is outside (0, 200000]"},
      {"--rates 3000,2000",
       "lowpass_corner_hz = 1200 Hz is not below the Nyquist frequency 1000 Hz"},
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
