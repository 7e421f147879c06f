// crest bench transport runs and reports every field (its figures are benchmarks, not checked
// here), against both floors of the same run: the raw UDP socket and Cyclone's own ddsperf.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/run_command.hpp"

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
