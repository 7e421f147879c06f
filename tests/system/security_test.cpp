// DDS-Security (issue 14): crest security init makes a CA, an identity per process and the
// operator's, governance and permissions that follow the deployment's wiring; crest security check
// says what is valid; a secured deployment runs on either vendor and records what the unsecured
// one records; bad files are refused before anything starts, naming the file; a participant
// without credentials is neither heard nor hears; an insider's identity cannot publish what its
// component does not. Domains 164-179.
#include <gtest/gtest.h>

#include <ctime>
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
  // Not valid yet: made ahead, for a rotation in 2099.
  const std::string ahead = crest::test::TempDir("security_ahead_of_time") + "/sec";
  ASSERT_EQ(Crest("security init " + kDeploy + "/local.yaml --out " + ahead + kDomains +
                  " --valid-from 2099-01-01 --days 1")
                .exit_code,
            0);
  const auto run = Launch(ahead, 164, ahead + "/../run/loop.csv");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find(ahead + "/identities/operator/cert.pem: it is not valid yet"),
            std::string::npos)
      << run.out;
  // A domain the files do not allow.
  const auto elsewhere = Launch(SecurityFolder(), 180, ahead + "/../run/loop.csv");
  EXPECT_EQ(elsewhere.exit_code, 2) << elsewhere.out;
  EXPECT_NE(elsewhere.out.find("grants domains 164-179, not domain 180"), std::string::npos)
      << elsewhere.out;
}

// Issue 35, finding 11: `init` left ca.key beside the identities, readable by every process; with
// it the identifier's permissions were re-signed to grant controller_config and its update was
// applied in a secured run. The key is now never in the folder, and a folder holding it (by name
// or by content) is refused by check and launch before anything starts.
TEST(SecurityFiles, TheCaKeyIsNeverInTheFolderAndAFolderHoldingItIsRefused) {
  const std::string dir = crest::test::TempDir("security_ca_key");
  const auto plain =
      Crest("security init " + kDeploy + "/local.yaml --out " + dir + "/sec" + kDomains);
  ASSERT_EQ(plain.exit_code, 0) << plain.out;
  EXPECT_NE(plain.out.find("the CA's key was not kept"), std::string::npos) << plain.out;
  for (const auto& e : fs::recursive_directory_iterator(dir + "/sec")) {
    EXPECT_NE(e.path().filename(), "ca.key") << e.path();
    if (e.is_regular_file()) {
      EXPECT_EQ(Text(e.path().string()).find("PRIVATE KEY") != std::string::npos,
                e.path().filename() == "key.pem")
          << e.path() << ": only the identities' own keys are private keys";
    }
  }
  EXPECT_EQ(nlohmann::json::parse(Text(dir + "/sec/manifest.json"))["ca_key"], "not kept");

  // Kept where the operator says, outside the folder, readable by its owner only.
  const std::string key = dir + "/offline/ca.key";
  const auto kept = Crest("security init " + kDeploy + "/local.yaml --out " + dir + "/kept" +
                          kDomains + " --ca-key " + key);
  ASSERT_EQ(kept.exit_code, 0) << kept.out;
  EXPECT_EQ(fs::status(key).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
  const auto pub = crest::test::RunCommand("openssl pkey -in " + key + " -pubout");
  const auto ca_pub =
      crest::test::RunCommand("openssl x509 -in " + dir + "/kept/ca.pem -noout -pubkey");
  EXPECT_EQ(pub.out, ca_pub.out) << "the kept key is the CA's";
  EXPECT_EQ(CheckJson(dir + "/kept")["ok"], true);
  // Inside the folder it is refused, naming both.
  const auto inside = Crest("security init " + kDeploy + "/local.yaml --out " + dir + "/in" +
                            kDomains + " --ca-key " + dir + "/in/identities/ca.key");
  EXPECT_EQ(inside.exit_code, 2) << inside.out;
  EXPECT_NE(inside.out.find("--ca-key " + dir + "/in/identities/ca.key is inside " + dir + "/in"),
            std::string::npos)
      << inside.out;

  // The key put back (as ca.key, or renamed among an identity's files): refused.
  for (const std::string where : {"/kept/ca.key", "/kept/identities/identifier/backup.pem"}) {
    SCOPED_TRACE(where);
    fs::copy_file(key, dir + where);
    const nlohmann::json report = CheckJson(dir + "/kept");
    EXPECT_EQ(report["ok"], false);
    EXPECT_EQ(report["ca_key_in_folder"], dir + where);
    const auto run = Launch(dir + "/kept", 164, dir + "/run/loop.csv");
    EXPECT_EQ(run.exit_code, 2) << run.out;
    EXPECT_NE(run.out.find(dir + where + ": the CA's private key is in the security folder"),
              std::string::npos)
        << run.out;
    EXPECT_EQ(run.out.find("configured"), std::string::npos) << "a process started";
    fs::remove(dir + where);
  }
}

// Finding 11: `--valid-from 2020-01-01 --days 1` made an already expired set without a word.
TEST(SecurityFiles, AnExpiredSetIsRefusedAtInitAndOneEndingSoonIsWarnedOf) {
  const std::string dir = crest::test::TempDir("security_expiry");
  const auto expired = Crest("security init " + kDeploy + "/local.yaml --out " + dir + "/old" +
                             kDomains + " --valid-from 2020-01-01 --days 1");
  EXPECT_EQ(expired.exit_code, 2) << expired.out;
  EXPECT_NE(expired.out.find("--valid-from 2020-01-01T00:00:00 with --days 1 ends "
                             "2020-01-02T00:00:00 UTC, which is past"),
            std::string::npos)
      << expired.out;
  EXPECT_FALSE(fs::exists(dir + "/old/ca.pem"));
  // Valid from 350 days ago for 365: it ends in 15 days.
  const std::time_t start = std::time(nullptr) - 350 * 86400;
  char day[16];
  std::strftime(day, sizeof day, "%Y-%m-%d", std::gmtime(&start));
  ASSERT_EQ(Crest("security init " + kDeploy + "/local.yaml --out " + dir + "/soon" + kDomains +
                  " --valid-from " + day + " --days 365")
                .exit_code,
            0);
  const nlohmann::json report = CheckJson(dir + "/soon");
  EXPECT_EQ(report["ok"], true) << "valid still";
  const std::string warnings = report["warnings"].dump();
  for (const char* what : {"the CA ", "identity operator (", "identity controller ("})
    EXPECT_NE(warnings.find(std::string(what)), std::string::npos) << what << " in " << warnings;
  EXPECT_NE(warnings.find("expires within 30 days"), std::string::npos) << warnings;
  const auto run = Launch(dir + "/soon", 177, dir + "/run/loop.csv", " --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("identity operator (" + dir +
                         "/soon/identities/operator/cert.pem) "
                         "expires within 30 days"),
            std::string::npos)
      << run.out;
  // The same set a year from its end warns of nothing.
  EXPECT_EQ(CheckJson(SecurityFolder())["warnings"].size(), 0u);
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

const std::string kRogueRun = "secured-rogue-run-169";  // given to the monitor as well

TEST(SecuredRun, ARogueParticipantIsNeitherHeardNorHearsAndAnInsiderCannotDrive) {
  const std::string dir = crest::test::TempDir("secured_rogue");
  const std::string deploy = crest::test::Variant(
      "local.yaml", dir + "/secured.yaml",
      {{"partition: crest\n", "partition: crest\nsecurity: { dir: " + SecurityFolder() + " }\n"}});
  fs::create_directories(dir + "/run");
  // A 4 s lockstep run (80000 samples, several seconds of wall time) with a known run id: long
  // enough for every attack below and the monitor's handshakes on a loaded 2-core host.
  ASSERT_GT(crest::test::StartRealtimeRun(dir + "/run", 169, "controller", 4.0, kRogueRun, deploy),
            0)
      << Text(dir + "/run/out");
  const std::string attacker = CREST_TEST_ATTACKER,
                    target = " 169 " + crest::test::RunPartition(dir + "/run") + " ";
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
  const auto seen = crest::test::CrestSplit("monitor " + deploy + " --domain 169 --run-id " +
                                            kRogueRun + " --duration-s 3 --json");
  ASSERT_EQ(seen.exit_code, 0) << seen.err;
  const auto j = nlohmann::json::parse(seen.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << seen.out;
  for (const char* c : {"plant_emulator", "encoder_acquisition", "reset_controller",
                        "actuator_output", "frequency_identifier"})
    EXPECT_TRUE(j.contains(c)) << c << ": " << j.dump(2);
  const auto unseen =
      crest::test::CrestSplit("monitor " + kDeploy + "/local.yaml --domain 169 --run-id " +
                              kRogueRun + " --duration-s 0.6 --json");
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

// Issue 35, finding 4, secured: with the identifier's identity (an insider: component_status is
// every identity's to publish), statuses "finished" for all five components gave exit 0 after "0 of
// 24000 samples". Its statuses are not sealed by the processes they name: dropped, the run goes to
// its end (the record whole, as crest simulate's) and fails naming them.
TEST(SecuredRun, AnInsidersForgedStatusesAreDroppedAndTheRunFailsNamingThem) {
  const std::string dir = crest::test::TempDir("secured_statuses");
  const std::string deploy = crest::test::Variant(
      "local.yaml", dir + "/secured.yaml",
      {{"partition: crest\n", "partition: crest\nsecurity: { dir: " + SecurityFolder() + " }\n"}});
  fs::create_directories(dir + "/run");
  ASSERT_GT(crest::test::StartRealtimeRun(dir + "/run", 173, "controller", 4.0, "", deploy), 0)
      << Text(dir + "/run/out");
  const auto forged = crest::test::RunCommand(
      "CREST_ATTACKER_IDENTITY=" + SecurityFolder() + ":identifier " + CREST_TEST_ATTACKER +
      " 173 " + crest::test::RunPartition(dir + "/run") + " status finished 1.0");
  ASSERT_EQ(forged.exit_code, 0) << forged.out;
  ASSERT_EQ(crest::test::WaitForExitCode(dir + "/run"), "1\n") << Text(dir + "/run/out");
  const std::string out = Text(dir + "/run/out");
  crest::test::ExpectForgedStatusesOfAllFiveNamed(out);
  const auto plain = Crest("simulate " + kDeploy + "/local.yaml --duration-s 4 --record " + dir +
                           "/plain/loop.csv");
  ASSERT_EQ(plain.exit_code, 0) << plain.out;
  EXPECT_EQ(crest::test::Lines(dir + "/run/loop.csv.partial"), 80001u) << "the run went to its end";
  EXPECT_EQ(Text(dir + "/run/loop.csv.partial"), Text(dir + "/plain/loop.csv"));
  std::cout << forged.out;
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
  // The operator's name is in the run's log with the answer (issue 35, item 1).
  EXPECT_NE(run.out.find("reset_controller: configuration 1 from " + crest::test::ThisUserAtHost() +
                         ", crest launch --update applied at sample 3000"),
            std::string::npos)
      << run.out;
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
