// Statuses sealed by the process that says them (runtime/status_seal.hpp; issue 35, item 2): what
// is admitted and what is not, the run id's tag and checks, and the seal and the tag recomputed
// independently (Python's hmac and hashlib over the documented bytes).
#include "runtime/status_seal.hpp"

#include <gtest/gtest.h>

#include <set>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "runtime/deploy.hpp"
#include "support/run_command.hpp"

namespace crest::runtime {
namespace {

DeploySpec Lab(const std::string& run_id) {
  DeploySpec spec =
      LoadDeploy(CREST_SOURCE_DIR "/deploy/lab-two-hosts.yaml", components::CrestCatalog());
  spec.run_id = run_id;
  return spec;
}

messages::ComponentStatus StatusOf(const std::string& name, uint64_t k) {
  messages::ComponentStatus s{};
  s.k = k;
  s.stamp_ns = -3;
  messages::SetText(s.name, name);
  s.state = messages::ComponentState::kRunning;
  s.samples = 1234;
  s.rate_hz = 20000.0;
  messages::SetText(s.last_error, "none");
  return s;
}

constexpr const char* kId = "0123456789abcdef-lab";

TEST(StatusSeal, AStatusCountsOnlyFromTheProcessTheDeploymentPlacesItsComponentIn) {
  const DeploySpec lab = Lab(kId);
  StatusSeal speaker(lab), reader(lab);
  messages::ComponentStatus s = StatusOf("frequency_identifier", 10);
  speaker.Seal(s, "identifier");
  EXPECT_TRUE(reader.Admit(s));
  // Every process of the deployment holds the run id, but another one's seal is not this
  // component's: the controller's process cannot say the identifier runs.
  messages::ComponentStatus other = StatusOf("frequency_identifier", 11);
  speaker.Seal(other, "controller");
  EXPECT_FALSE(reader.Admit(other));
  // A process the deployment does not have, and a component it does not have.
  messages::ComponentStatus stranger = StatusOf("frequency_identifier", 12);
  speaker.Seal(stranger, "attacker");
  EXPECT_FALSE(reader.Admit(stranger));
  messages::ComponentStatus unknown = StatusOf("laser_cutter", 13);
  speaker.Seal(unknown, "identifier");
  EXPECT_FALSE(reader.Admit(unknown));
  EXPECT_EQ(reader.refused(), 3u);
  EXPECT_EQ(reader.refused_names(),
            (std::vector<std::string>{"frequency_identifier", "laser_cutter"}));
}

TEST(StatusSeal, AReplayedOrOlderStatusIsRefusedAndANewerOneTaken) {
  const DeploySpec lab = Lab(kId);
  StatusSeal speaker(lab), reader(lab);
  messages::ComponentStatus first = StatusOf("reset_controller", 100);
  speaker.Seal(first, "controller");
  messages::ComponentStatus older = StatusOf("reset_controller", 99);
  speaker.Seal(older, "controller");
  messages::ComponentStatus newer = StatusOf("reset_controller", 101);
  speaker.Seal(newer, "controller");
  ASSERT_TRUE(reader.Admit(first));
  EXPECT_FALSE(reader.Admit(first)) << "the same status again: a replay";
  EXPECT_FALSE(reader.Admit(older));
  EXPECT_TRUE(reader.Admit(newer));
  // Indices are per process: the emulator's own sequence is not held against the controller's.
  messages::ComponentStatus emulator = StatusOf("plant_emulator", 5);
  speaker.Seal(emulator, "emulator");
  EXPECT_TRUE(reader.Admit(emulator));
  // A process restarted within the run starts from the wall clock: newer than the one it replaces.
  const uint64_t before = StatusIndexBase();
  EXPECT_GT(StatusIndexBase(), 1'700'000'000'000'000'000u);  // ns since 1970: after 2023
  EXPECT_GE(StatusIndexBase(), before);
}

TEST(StatusSeal, EveryFieldIsCoveredAndAnotherRunsIdSealsNothingHere) {
  const DeploySpec lab = Lab(kId);
  StatusSeal speaker(lab);
  messages::ComponentStatus sealed = StatusOf("actuator_output", 7);
  speaker.Seal(sealed, "actuator");
  // One change in any field (a byte past a text's end too: fixed arrays travel whole) and the seal
  // no longer holds.
  const std::vector<std::function<void(messages::ComponentStatus&)>> changes = {
      [](auto& s) { ++s.k; },
      [](auto& s) { ++s.stamp_ns; },
      [](auto& s) { s.name[20] = 'x'; },
      [](auto& s) { s.state = messages::ComponentState::kFinished; },
      [](auto& s) { ++s.samples; },
      [](auto& s) { ++s.late; },
      [](auto& s) { ++s.missed_deadlines; },
      [](auto& s) { ++s.sequence_gaps; },
      [](auto& s) { ++s.invalid_dropped; },
      [](auto& s) { ++s.failed_writes; },
      [](auto& s) { ++s.window_dropped; },
      [](auto& s) { ++s.bounds_dropped; },
      [](auto& s) { ++s.trips; },
      [](auto& s) { s.rate_hz = std::nextafter(s.rate_hz, 1e9); },
      [](auto& s) { s.step_time_last_us = 1.0; },
      [](auto& s) { s.step_time_max_us = 1.0; },
      [](auto& s) { s.last_error[255] = 'x'; },
      [](auto& s) { s.seal[15] ^= 1; },
  };
  ASSERT_EQ(changes.size(), 18u) << "one change per field of ComponentStatus";
  for (size_t i = 0; i < changes.size(); ++i) {
    StatusSeal reader(lab);
    messages::ComponentStatus s = sealed;
    changes[i](s);
    EXPECT_FALSE(reader.Admit(s)) << "change " << i;
  }
  StatusSeal reader(lab);
  EXPECT_TRUE(reader.Admit(sealed)) << "unchanged";
  // Sealed under another run's id, or under none, it is not this run's.
  for (const std::string& id : {std::string("0123456789abcdef-lab2"), std::string()}) {
    messages::ComponentStatus s = StatusOf("actuator_output", 8);
    StatusSeal(Lab(id)).Seal(s, "actuator");
    EXPECT_FALSE(reader.Admit(s)) << "id '" << id << "'";
  }
}

TEST(StatusSeal, EachHostsLauncherSpeaksForItselfOnly) {
  const DeploySpec lab = Lab(kId);
  StatusSeal speaker(lab), reader(lab);
  // Two launchers (one a host), each with its own sequence: both heard.
  messages::ComponentStatus stage = StatusOf("launcher", 500), analysis = StatusOf("launcher", 20);
  speaker.Seal(stage, LauncherProcess("stage"));
  speaker.Seal(analysis, LauncherProcess("analysis"));
  EXPECT_TRUE(reader.Admit(stage));
  EXPECT_TRUE(reader.Admit(analysis));
  messages::ComponentStatus elsewhere = StatusOf("launcher", 900);
  speaker.Seal(elsewhere, LauncherProcess("elsewhere"));
  EXPECT_FALSE(reader.Admit(elsewhere));
  messages::ComponentStatus as_process = StatusOf("launcher", 901);
  speaker.Seal(as_process, "emulator");
  EXPECT_FALSE(reader.Admit(as_process));
}

TEST(RunId, IsCheckedNamingWhereItCameFromAndNeverShownBack) {
  for (const std::string& bad :
       {std::string("short"), std::string(15, 'a'), std::string(65, 'a'),
        std::string("0123456789abcdef spaces"), std::string("0123456789abcdef/../x")}) {
    try {
      CheckRunId(bad, "CREST_RUN_ID");
      ADD_FAILURE() << "'" << bad << "' was accepted";
    } catch (const InvalidSpec& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("CREST_RUN_ID: a run id is 16 to 64 of [A-Za-z0-9_-] (this one has " +
                          std::to_string(bad.size()) + " characters"),
                std::string::npos)
          << what;
      EXPECT_EQ(what.find(bad), std::string::npos) << "a secret in a message: " << what;
    }
  }
  EXPECT_NO_THROW(CheckRunId(std::string(16, 'a'), "--run-id"));
  EXPECT_NO_THROW(CheckRunId(std::string(64, 'Z'), "--run-id"));
  std::set<std::string> ids;
  for (int i = 0; i < 100; ++i) {
    const std::string id = NewRunId();
    ASSERT_EQ(id.size(), 32u);
    ASSERT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos) << id;
    EXPECT_NO_THROW(CheckRunId(id, "crest run-id"));
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 100u);
}

TEST(RunId, ThePartitionCarriesItsTagAndNotTheId) {
  DeploySpec lab = Lab(kId);
  const std::string tag = RunTag(kId);
  ASSERT_EQ(tag.size(), 16u);
  EXPECT_EQ(tag[0], 'r');
  EXPECT_EQ(lab.DdsPartition(), "crest." + tag);
  EXPECT_EQ(lab.DdsPartition().find(kId), std::string::npos);
  EXPECT_NE(RunTag(std::string(kId) + "2"), tag);
  lab.run_id.clear();
  EXPECT_EQ(lab.DdsPartition(), "crest") << "no run id: the partition alone (systemd units)";
}

// The seal and the tag as the header documents them, computed by Python's hmac and hashlib: a
// participant written in another language can seal and check statuses from the words alone.
TEST(StatusSeal, SealAndTagAreTheDocumentedHmacAndHash) {
  const DeploySpec lab = Lab(kId);
  messages::ComponentStatus s = StatusOf("reset_controller", 77);
  s.deployment[0] = 0xab;  // the deployment's digest and entry are sealed too
  s.entries = 12;
  s.entry = 3;
  messages::SetText(s.entry_name, "params/x.yaml");
  s.entry_digest[15] = 0x5c;
  s.launched = true;
  StatusSeal(lab).Seal(s, "controller");
  std::string mine;
  for (const uint8_t b : s.seal)
    mine += "0123456789abcdef"[b >> 4], mine += "0123456789abcdef"[b & 15];
  const std::string script =
      "import hmac, hashlib, struct\n"
      "pad = lambda t, n: t.encode() + bytes(n - len(t))\n"
      "body = (b'crest status\\0controller\\0' + struct.pack('<Qq', 77, -3)"
      " + pad('reset_controller', 64) + struct.pack('<Q', 2) + struct.pack('<Q', 1234)"
      " + struct.pack('<Q', 0) * 8 + struct.pack('<ddd', 20000.0, 0.0, 0.0) + pad('none', 256)"
      " + bytes([0xab]) + bytes(15) + struct.pack('<QQ', 12, 3) + pad('params/x.yaml', 256)"
      " + bytes(15) + bytes([0x5c]) + struct.pack('<Q', 1))\n"
      "key = b'crest status key\\0' + b'" +
      std::string(kId) +
      "'\n"
      "print(hmac.new(key, body, hashlib.sha256).hexdigest()[:32])\n"
      "print('r' + hashlib.sha256(b'crest run tag\\x00" +
      std::string(kId) + "').hexdigest()[:15])\n";
  const auto r = test::RunCommand("/usr/bin/python3 -c \"" + script + "\"");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, mine + "\n" + RunTag(kId) + "\n");
}

}  // namespace
}  // namespace crest::runtime
