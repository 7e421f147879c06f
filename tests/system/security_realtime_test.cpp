// DDS-Security in realtime (issue 14), a binary of its own run alone: wall-clock loops. Domain 172.
//
// Cyclone DDS secured carries the five-process 4 kHz loop of local-realtime.yaml. Fast DDS secured
// does not, on a 2-core host: it sustains about 2300 samples/s even in lockstep, so its commands
// queue and the stage's watchdog goes safe (README, "The cost of DDS-Security"; with the encoder,
// controller and actuator in one process it ran whole in 2 runs of 3, which is no test).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

using crest::test::Crest;
using crest::test::kDeploy;

TEST(SecuredRealtime, TheFiveProcessFourKilohertzLoopRunsWholeOnCycloneDds) {
  const std::string dir = crest::test::TempDir("secured_realtime");
  const std::string deploy = kDeploy + "/local-realtime.yaml", sec = dir + "/sec";
  ASSERT_EQ(Crest("security init " + deploy + " --out " + sec + " --domains 172-172").exit_code, 0);
  const auto r = crest::test::CrestSplit("launch " + deploy + " --security " + sec +
                                         " --domain 172 --duration-s 1 --json --run-dir " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["recorded"].get<uint64_t>(), 4000u) << j.dump(2);
  // Late commands are held and counted; never deadline_periods of them in a row (a trip).
  EXPECT_EQ(j["components"]["plant_emulator"]["trips"].get<uint64_t>(), 0u) << j.dump(2);
}

}  // namespace
