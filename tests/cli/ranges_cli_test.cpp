// Every numeric option has a documented range: a value outside it, not finite or not a number is
// exit 2 naming the option and the value, before anything runs (the values the attacks used).
#include <gtest/gtest.h>

#include "support/run_command.hpp"

namespace {

struct Case {
  std::string args, says;
};

TEST(CrestOptions, OutOfRangeNonFiniteAndNonNumbersAreRefusedNamingTheOption) {
  const std::string deploy = std::string(CREST_SOURCE_DIR) + "/deploy/local.yaml";
  const std::string design = std::string(CREST_SOURCE_DIR) + "/deploy/designs/paper_table1.yaml";
  const std::vector<Case> cases = {
      {"launch " + deploy + " --duration-s -1", "--duration-s: -1 is outside (0, 86400]"},
      {"launch " + deploy + " --duration-s nan", "--duration-s: nan is not a finite number"},
      {"launch " + deploy + " --duration-s 1e12", "--duration-s: 1e12 is outside (0, 86400]"},
      {"simulate " + deploy + " --duration-s inf", "--duration-s: inf is not a finite number"},
      {"launch " + deploy + " --domain 233", "--domain: 233 is outside [0, 232]"},
      {"df " + std::string(CREST_SOURCE_DIR) +
           "/deploy/designs/paper_table1.yaml --eval-hz 10 --harmonics 100000001",
       "--harmonics: 100000001 is outside [1, 1001]"},
      {"identify " + design + " --amplitude-m 1e300", "--amplitude-m: 1e300 is outside (0, 1]"},
      {"identify " + design + " --points 0", "--points: 0 is outside [1, 10000]"},
      {"bode " + design + " --p 1,1.5", "--p: 1.5 is outside [0, 1]"},
      {"monitor " + deploy + " --interval-s 0", "--interval-s: 0 is outside [0.01, 3600]"},
      {"launch " + deploy + " --timeout-s abc", "--timeout-s: abc is not a number"},
  };
  for (const Case& c : cases) {
    const auto r = crest::test::Crest(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << c.args << "\n" << r.out;
  }
}

}  // namespace
