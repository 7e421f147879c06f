// crest bench transport runs and reports every field (its figures are benchmarks, not checked
// here).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/run_command.hpp"

namespace {

TEST(CrestBenchTransport, ReportsEveryPathWithRatiosToTheUdpFloor) {
  const auto r = crest::test::Crest(
      "bench transport --backends udp,memory,cyclonedds --samples 200 --warmup 20 --domain 180 "
      "--json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  ASSERT_EQ(j["results"].size(), 3u);
  for (const auto& p : j["results"]) {
    for (const char* key :
         {"median_us", "p99_us", "p999_us", "max_us", "ratio_median", "ratio_p99"})
      EXPECT_TRUE(p[key].is_number()) << p["path"] << " " << key;
    EXPECT_LE(p["median_us"].get<double>(), p["p99_us"].get<double>());
    EXPECT_LE(p["p99_us"].get<double>(), p["max_us"].get<double>());
  }
  EXPECT_EQ(j["results"][0]["ratio_median"].get<double>(), 1.0);
  EXPECT_EQ(crest::test::Crest("bench transport --backends carrier-pigeon").exit_code, 2);
}

}  // namespace
