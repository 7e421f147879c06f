#include "transport/validation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "transport/bus.hpp"

namespace crest::transport {
namespace {

TEST(WriterGate, OnceLimitedOnlyTheWritersHeardBeforeAreAdmitted) {
  WriterGate gate;
  EXPECT_TRUE(gate.Admit(7));  // link probes, before the start
  EXPECT_TRUE(gate.Admit(9));
  gate.Limit(2);
  EXPECT_TRUE(gate.Admit(7));
  EXPECT_FALSE(gate.Admit(11));  // joined after the start
  EXPECT_TRUE(gate.Admit(9));
  WriterGate first;  // limited before anyone was heard: the first one
  first.Limit(1);
  EXPECT_TRUE(first.Admit(5));
  EXPECT_FALSE(first.Admit(6));
  EXPECT_TRUE(first.Admit(5));
  WriterGate none;
  none.Limit(0);
  EXPECT_FALSE(none.Admit(1));
  WriterGate open;  // never limited (a launcher's status reader): everyone, beyond those remembered
  for (uint64_t w = 0; w < 3 * WriterGate::kMaxWriters; ++w) EXPECT_TRUE(open.Admit(w)) << w;
}

// A sample stream between processes: only a writer heard probing is ever admitted, so a stray
// writer that sends data first (quicker than the deployment's own, before or after the start)
// never takes the deployment writer's place.
TEST(WriterGate, WithProbesRequiredOnlyAWriterThatProbedIsAdmitted) {
  WriterGate gate;
  gate.RequireProbes();
  EXPECT_FALSE(gate.Admit(3));  // data of a writer that never probed, before the start
  EXPECT_EQ(gate.heard(), 0);
  EXPECT_TRUE(gate.Admit(7, true));  // the deployment's writer probes
  EXPECT_TRUE(gate.Admit(7, true));  // and again (best effort): still one writer
  EXPECT_EQ(gate.heard(), 1);
  gate.Limit(1);
  EXPECT_FALSE(gate.Admit(3));        // after the start: still never heard
  EXPECT_FALSE(gate.Admit(9, true));  // a probe after the start: too late
  EXPECT_TRUE(gate.Admit(7));
  EXPECT_EQ(gate.heard(), 1);
  WriterGate quiet;  // the deployment's writer unheard at the start: nobody is admitted
  quiet.RequireProbes();
  quiet.Limit(1);
  EXPECT_FALSE(quiet.Admit(3));
  EXPECT_FALSE(quiet.Admit(3, true));  // limited before the first probe: one is not enough
  EXPECT_EQ(quiet.heard(), 0);
}

TEST(Validate, PhysicalValuesMustBeFinite) {
  messages::Position p;
  EXPECT_EQ(Validate(p), nullptr);
  p.position_m = NAN;
  EXPECT_STREQ(Validate(p), "position_m is not finite");
  p.position_m = INFINITY;
  EXPECT_STREQ(Validate(p), "position_m is not finite");
  messages::LoopSignals b;
  b.count = 10;
  EXPECT_EQ(Validate(b), nullptr);
  b.u[57] = -INFINITY;
  EXPECT_STREQ(Validate(b), "u has a non-finite entry");
}

TEST(Validate, SizesAndEnumerations) {
  messages::LoopSignals b;
  b.count = 0;
  EXPECT_STREQ(Validate(b), "count outside 1..100");
  b.count = 101;
  EXPECT_STREQ(Validate(b), "count outside 1..100");
  b.count = 3;
  b.reset[1] = 7;
  EXPECT_STREQ(Validate(b), "reset flag is not 0 or 1");
  messages::ExcitationPlan plan;
  plan.lines = 300;
  EXPECT_STREQ(Validate(plan), "lines exceeds 256");
  plan.lines = 2;
  plan.frequency_hz[0] = 10.0;
  EXPECT_STREQ(Validate(plan), "frequency_hz of a line is not positive");
  messages::ControllerConfig config;
  config.kind = messages::ConfigKind::kFractions;
  config.gamma = 1.5;
  EXPECT_STREQ(Validate(config), "gamma or p outside [0, 1]");
  config.kind = static_cast<messages::ConfigKind>(9);
  EXPECT_NE(Validate(config), nullptr);
}

TEST(Validate, TextFieldsMustBeTerminated) {
  messages::ComponentStatus s;
  messages::SetText(s.name, "controller");
  EXPECT_EQ(Validate(s), nullptr);
  EXPECT_EQ(messages::Text(s.name), "controller");
  s.name.fill('x');
  EXPECT_STREQ(Validate(s), "name is not NUL-terminated");
  messages::SetText(s.name, std::string(500, 'y'));  // truncated, still terminated
  EXPECT_EQ(Validate(s), nullptr);
  EXPECT_EQ(messages::Text(s.name).size(), 63u);
}

}  // namespace
}  // namespace crest::transport
