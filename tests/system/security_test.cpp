// DDS-Security (issue 14): crest security init makes a CA, an identity per process and the
// operator's, governance and permissions that follow the deployment's wiring; crest security check
// says what is valid; a secured deployment runs on either vendor and records what the unsecured
// one records; bad files are refused before anything starts, naming the file; a participant
// without credentials is neither heard nor hears; an insider's identity cannot publish what its
// component does not. Domains 164-179.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/run_command.hpp"
#include "support/runs.hpp"

namespace {

namespace fs = std::filesystem;
using crest::test::Crest;
using crest::test::kDeploy;
using crest::test::Text;

const std::string kDomains = " --domains 164-179";

// A security folder for deploy/local.yaml (made once per test binary: about 0.5 s).
std::string SecurityFolder() {
  static const std::string dir = [] {
    const std::string d = crest::test::TempDir("security") + "/sec";
    const auto r = Crest("security init " + kDeploy + "/local.yaml --out " + d + kDomains);
    EXPECT_EQ(r.exit_code, 0) << r.out;
    return d;
  }();
  return dir;
}

// A copy of the folder to spoil.
std::string CopyOf(const std::string& name) {
  const std::string copy = crest::test::TempDir(name) + "/sec";
  fs::copy(SecurityFolder(), copy, fs::copy_options::recursive);
  return copy;
}

nlohmann::json CheckJson(const std::string& dir, int domain = 164) {
  const auto r = Crest("security check " + dir + " " + kDeploy + "/local.yaml --json --domain " +
                       std::to_string(domain));
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 2) << r.out;
  return nlohmann::json::parse(r.out.substr(r.out.find('{')));
}

const nlohmann::json& Identity(const nlohmann::json& report, const std::string& name) {
  for (const auto& i : report["identities"])
    if (i["identity"] == name) return i;
  static const nlohmann::json none;
  ADD_FAILURE() << name << " not in " << report.dump(2);
  return none;
}

crest::test::CommandResult Launch(const std::string& security, int domain,
                                  const std::string& record, const std::string& extra = "") {
  return Crest("launch " + kDeploy + "/local.yaml --domain " + std::to_string(domain) +
               " --duration-s 0.3 --force --record " + record + " --run-dir " +
               fs::path(record).parent_path().string() +
               (security.empty() ? "" : " --security " + security) + extra);
}

TEST(SecurityFiles, InitMakesAnIdentityPerProcessAndTheOperatorWithTheWiringsGrants) {
  const nlohmann::json report = CheckJson(SecurityFolder());
  EXPECT_TRUE(report["ok"].get<bool>()) << report.dump(2);
  ASSERT_EQ(report["identities"].size(), 6u);  // five processes and the operator
  for (const auto& i : report["identities"]) {
    EXPECT_TRUE(i["valid"].get<bool>()) << i.dump(2);
    EXPECT_TRUE(i["missing"].empty() && i["extra"].empty()) << i.dump(2);
  }
  // What each may do is its components' declared ports (and component_status), nothing more.
  const std::string sec = SecurityFolder();
  const std::string encoder = Text(sec + "/identities/encoder/permissions.xml");
  EXPECT_NE(encoder.find("<publish><topics><topic>component_status</topic><topic>position</topic>"
                         "</topics>"),
            std::string::npos)
      << encoder;
  EXPECT_NE(encoder.find("<subscribe><topics><topic>component_status</topic><topic>encoder_counts"
                         "</topic></topics>"),
            std::string::npos)
      << encoder;
  EXPECT_NE(encoder.find("<subject_name>CN=encoder,O=crest,C=NL</subject_name>"),
            std::string::npos);
  EXPECT_NE(encoder.find("<default>DENY</default>"), std::string::npos);
  const std::string op = Text(sec + "/identities/operator/permissions.xml");
  EXPECT_NE(op.find("<publish><topics><topic>component_status</topic><topic>controller_config"
                    "</topic><topic>excitation_plan</topic></topics>"),
            std::string::npos)
      << op;
  // Only the controller's identity may publish control_effort.
  for (const char* other : {"emulator", "encoder", "actuator", "identifier", "operator"})
    EXPECT_EQ(Text(sec + "/identities/" + other + "/permissions.xml")
                  .find("<publish><topics><topic>component_status</topic><topic>control_effort"),
              std::string::npos)
        << other;
  const std::string governance = Text(sec + "/governance_encrypt.xml");
  for (const char* rule : {"<enable_join_access_control>true", "<discovery_protection_kind>ENCRYPT",
                           "<liveliness_protection_kind>ENCRYPT", "<data_protection_kind>ENCRYPT",
                           "<allow_unauthenticated_participants>false"})
    EXPECT_NE(governance.find(rule), std::string::npos) << rule;
  EXPECT_NE(Text(sec + "/governance_sign.xml").find("<data_protection_kind>SIGN"),
            std::string::npos);
  // A deploy file may name its folder before the folder exists: init reads it to make the folder.
  const std::string ahead = crest::test::TempDir("security_ahead");
  const std::string named =
      crest::test::Variant("local.yaml", ahead + "/local.yaml",
                           {{"partition: crest\n", "partition: crest\nsecurity: { dir: sec }\n"}});
  const auto made = Crest("security init " + named + " --out " + ahead + "/sec" + kDomains);
  EXPECT_EQ(made.exit_code, 0) << made.out;
  EXPECT_EQ(CheckJson(ahead + "/sec")["ok"], true);
  // An existing folder is not overwritten without --force.
  const auto again = Crest("security init " + kDeploy + "/local.yaml --out " + sec + kDomains);
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.out.find("exists and is not empty"), std::string::npos) << again.out;
}

TEST(SecurityFiles, FaultsAreNamedAndRefusedBeforeAnythingStarts) {
  struct Fault {
    std::string name, spoiled_file, expected;
    std::function<void(const std::string&)> spoil;
  };
  const std::vector<Fault> faults = {
      {"tampered", "identities/encoder/permissions.p7s",
       "its signature does not verify against the CA",
       [](const std::string& dir) {
         // The encoder grants itself drive_command.
         std::string text = Text(dir + "/identities/encoder/permissions.p7s");
         text.replace(text.find("<topic>position</topic>"), 23, "<topic>drive_command</topic>");
         std::ofstream(dir + "/identities/encoder/permissions.p7s") << text;
       }},
      {"other_ca", "identities/controller/cert.pem", "it was not issued by the CA",
       [](const std::string& dir) {
         const std::string other = crest::test::TempDir("security_other") + "/sec";
         Crest("security init " + kDeploy + "/local.yaml --out " + other + kDomains);
         for (const char* f : {"cert.pem", "key.pem", "permissions.p7s"})
           fs::copy_file(other + "/identities/controller/" + f, dir + "/identities/controller/" + f,
                         fs::copy_options::overwrite_existing);
       }},
      {"missing_key", "identities/actuator/key.pem", "missing (identity actuator",
       [](const std::string& dir) { fs::remove(dir + "/identities/actuator/key.pem"); }},
  };
  for (const Fault& f : faults) {
    SCOPED_TRACE(f.name);
    const std::string dir = CopyOf("security_" + f.name);
    f.spoil(dir);
    const nlohmann::json report = CheckJson(dir);
    EXPECT_FALSE(report["ok"].get<bool>());
    const std::string identity = fs::path(f.spoiled_file).parent_path().filename().string();
    const auto& i = Identity(report, identity);
    EXPECT_FALSE(i["valid"].get<bool>());
    EXPECT_NE(i["fault"].get<std::string>().find(dir + "/" + f.spoiled_file + ": " + f.expected),
              std::string::npos)
        << i.dump(2);
    const auto run = Launch(dir, 164, dir + "/../run/loop.csv");
    EXPECT_EQ(run.exit_code, 2) << run.out;
    EXPECT_NE(run.out.find(dir + "/" + f.spoiled_file + ": " + f.expected), std::string::npos)
        << run.out;
    EXPECT_EQ(run.out.find("configured"), std::string::npos) << "a process started";
  }
  // Expired: made valid for one day in 2020.
  const std::string expired = crest::test::TempDir("security_expired") + "/sec";
  ASSERT_EQ(Crest("security init " + kDeploy + "/local.yaml --out " + expired + kDomains +
                  " --valid-from 2020-01-01 --days 1")
                .exit_code,
            0);
  const auto run = Launch(expired, 164, expired + "/../run/loop.csv");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find(expired + "/identities/operator/cert.pem: it has expired"),
            std::string::npos)
      << run.out;
  // A domain the files do not allow.
  const auto elsewhere = Launch(SecurityFolder(), 180, expired + "/../run/loop.csv");
  EXPECT_EQ(elsewhere.exit_code, 2) << elsewhere.out;
  EXPECT_NE(elsewhere.out.find("grants domains 164-179, not domain 180"), std::string::npos)
      << elsewhere.out;
}

TEST(SecuredRun, BothVendorsRecordWhatTheUnsecuredRunRecords) {
  const std::string dir = crest::test::TempDir("secured_run");
  const auto plain = Launch("", 165, dir + "/plain/loop.csv");
  ASSERT_EQ(plain.exit_code, 0) << plain.out;
  const std::string reference = Text(dir + "/plain/loop.csv");
  EXPECT_EQ(crest::test::Lines(dir + "/plain/loop.csv"), 6001u);
  for (const std::string bus : {"cyclonedds", "fastdds"}) {
    SCOPED_TRACE(bus);
    const auto secured =
        Launch(SecurityFolder(), 166, dir + "/" + bus + "/loop.csv", " --bus " + bus);
    ASSERT_EQ(secured.exit_code, 0) << secured.out;
    EXPECT_EQ(Text(dir + "/" + bus + "/loop.csv"), reference) << "the records differ";
  }
  // protection: sign, from the deploy file.
  const std::string signed_deploy = crest::test::Variant(
      "local.yaml", dir + "/signed.yaml",
      {{"partition: crest\n",
        "partition: crest\nsecurity: { dir: " + SecurityFolder() + ", protection: sign }\n"}});
  const auto sign =
      Crest("launch " + signed_deploy + " --domain 167 --duration-s 0.3 --force --record " + dir +
            "/sign/loop.csv --run-dir " + dir + "/sign");
  ASSERT_EQ(sign.exit_code, 0) << sign.out;
  EXPECT_EQ(Text(dir + "/sign/loop.csv"), reference);
}

TEST(SecuredRun, MixedVendorsAreRefusedSayingWhy) {
  const std::string dir = crest::test::TempDir("secured_mixed");
  const auto r = Launch(SecurityFolder(), 168, dir + "/loop.csv", " --bus emulator=fastdds");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("a secured deployment uses one DDS vendor: process emulator uses fastdds, "
                       "process encoder uses cyclonedds"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("configured"), std::string::npos) << "a process started";
}

TEST(SecuredRun, ARogueParticipantIsNeitherHeardNorHearsAndAnInsiderCannotDrive) {
  const std::string dir = crest::test::TempDir("secured_rogue");
  const std::string deploy = crest::test::Variant(
      "local.yaml", dir + "/secured.yaml",
      {{"partition: crest\n", "partition: crest\nsecurity: { dir: " + SecurityFolder() + " }\n"}});
  fs::create_directories(dir + "/run");
  // A 4 s lockstep run (80000 samples, several seconds of wall time) with a known run id: long
  // enough for every attack below and the monitor's handshakes on a loaded 2-core host.
  ASSERT_GT(crest::test::StartRealtimeRun(dir + "/run", 169, "controller", 4.0, "rogue", deploy), 0)
      << Text(dir + "/run/out");
  const std::string attacker = CREST_TEST_ATTACKER, target = " 169 crest.rogue ";
  // Without credentials, on either vendor: forged drive commands and efforts for samples still
  // to come, a live update (p = 0.25 at sample 30000), a second actuator answering every encoder
  // sample, and a listener.
  const auto drive = crest::test::RunCommand(attacker + target + "drive_command 30000 0.5 200");
  const auto effort = crest::test::RunCommand("CREST_ATTACKER_BUS=fastdds " + attacker + target +
                                              "control_effort 32000 0.5 200");
  const auto update =
      crest::test::RunCommand(attacker + target + "controller_config 30000 0.25 50");
  EXPECT_NE(update.out.find("sent 50"), std::string::npos) << update.out;
  const auto follow = crest::test::RunCommand(attacker + target + "follow 0.7 0.3");
  const auto listen = crest::test::RunCommand(attacker + target + "listen 0.3");
  EXPECT_NE(follow.out.find("followed: 0 drive commands sent"), std::string::npos) << follow.out;
  EXPECT_NE(listen.out.find("heard 0"), std::string::npos) << listen.out;
  // crest monitor sees the run with the operator's identity (its secure handshakes with six
  // participants take a few hundred ms here, seconds when other tests load the host), and nothing
  // without it.
  const auto seen = crest::test::CrestSplit("monitor " + deploy +
                                            " --domain 169 --run-id rogue --duration-s 3 --json");
  ASSERT_EQ(seen.exit_code, 0) << seen.err;
  const auto j = nlohmann::json::parse(seen.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << seen.out;
  for (const char* c : {"plant_emulator", "encoder_acquisition", "reset_controller",
                        "actuator_output", "frequency_identifier"})
    EXPECT_TRUE(j.contains(c)) << c << ": " << j.dump(2);
  const auto unseen = crest::test::CrestSplit(
      "monitor " + kDeploy + "/local.yaml --domain 169 --run-id rogue --duration-s 0.6 --json");
  EXPECT_EQ(unseen.out.find("plant_emulator"), std::string::npos) << unseen.out;
  // With the encoder's identity (an insider): drive_command is not its to publish.
  for (const std::string bus : {"cyclonedds", "fastdds"}) {
    const auto insider = crest::test::RunCommand(
        "CREST_ATTACKER_BUS=" + bus + " CREST_ATTACKER_IDENTITY=" + SecurityFolder() + ":encoder " +
        attacker + target + "drive_command 30000 0.5 5");
    EXPECT_EQ(insider.exit_code, 3) << insider.out;
    EXPECT_NE(insider.out.find("refused: bus:"), std::string::npos) << insider.out;
    EXPECT_EQ(insider.out.find("publishing"), std::string::npos) << insider.out;
  }
  ASSERT_EQ(crest::test::WaitForExitCode(dir + "/run"), "0\n") << Text(dir + "/run/out");
  // Nothing it sent was applied: the record is crest simulate's, byte for byte.
  const auto plain = Crest("simulate " + kDeploy + "/local.yaml --duration-s 4 --record " + dir +
                           "/plain/loop.csv");
  ASSERT_EQ(plain.exit_code, 0) << plain.out;
  EXPECT_EQ(crest::test::Lines(dir + "/run/loop.csv"), 80001u);
  EXPECT_EQ(Text(dir + "/run/loop.csv"), Text(dir + "/plain/loop.csv")) << "the records differ";
}

TEST(SecuredRun, AnOperatorUpdateIsAppliedAtItsSampleAndNoOneElsesIs) {
  const std::string dir = crest::test::TempDir("secured_update");
  const std::string update = " --update 3000:p=0.25";
  // crest launch --update joins as the operator: applied at sample 3000, as crest simulate does.
  const auto run = Launch(SecurityFolder(), 171, dir + "/run/loop.csv", update + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const auto j = nlohmann::json::parse(run.out.substr(run.out.find("{\n")));
  ASSERT_EQ(j["config_status"].size(), 1u) << j.dump(2);
  EXPECT_TRUE(j["config_status"][0]["accepted"].get<bool>());
  EXPECT_EQ(j["config_status"][0]["applied_at_k"].get<uint64_t>(), 3000u);
  const auto sim = Crest("simulate " + kDeploy + "/local.yaml --duration-s 0.3" + update +
                         " --record " + dir + "/sim.csv");
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  EXPECT_EQ(Text(dir + "/run/loop.csv"), Text(dir + "/sim.csv"));
  // The same update from the identifier's identity: its permissions do not grant controller_config.
  const std::string attacker = CREST_TEST_ATTACKER;
  for (const std::string bus : {"cyclonedds", "fastdds"}) {
    const auto insider = crest::test::RunCommand(
        "CREST_ATTACKER_BUS=" + bus + " CREST_ATTACKER_IDENTITY=" + SecurityFolder() +
        ":identifier " + attacker + " 171 crest.x controller_config 3000 0.25 5");
    EXPECT_EQ(insider.exit_code, 3) << insider.out;
    EXPECT_NE(insider.out.find("refused: bus:"), std::string::npos) << insider.out;
  }
}

}  // namespace
