// One deployment, proven at start (runtime/deployment_digest.hpp; issue 37, item 2): the same
// deploy folder installed in two places has one digest; one byte changed in a parameter file, in a
// file a parameter file names, or a setting the command line changes makes another, and the
// difference is named with both digests, each the SHA-256 of the file's bytes as sha256sum gives
// it (an independent computation); the entries arrive one a status and the difference is known
// once its entry arrived.
#include "runtime/deployment_digest.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "catalog/catalog.hpp"
#include "common/version.hpp"
#include "runtime/deploy.hpp"
#include "support/run_command.hpp"

namespace crest::runtime {
namespace {

namespace fs = std::filesystem;

// deploy/ copied to a folder of its own: a host's installation.
std::string Installed(const std::string& name) {
  const std::string dir = test::TempDir("digest_" + name);
  fs::copy(CREST_SOURCE_DIR "/deploy", dir + "/deploy", fs::copy_options::recursive);
  return dir + "/deploy";
}

DeploymentDigest DigestOf(const std::string& deploy_dir, uint64_t samples = 24000) {
  return DigestDeployment(
      LoadDeploy(deploy_dir + "/lab-two-hosts.yaml", components::CrestCatalog()), samples, false);
}

// The first 16 hex digits of sha256sum's digest of a file.
std::string Sha256Sum(const std::string& file) {
  return test::RunCommand("sha256sum " + file + " | cut -c1-16 | tr -d '\\n'").out;
}

void Edit(const std::string& file, const std::string& from, const std::string& to) {
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " in " << file;
  text.replace(at, from.size(), to);
  std::ofstream(file) << text;
}

// Every entry of ours, as a peer's statuses would bring them.
PeerDigest AsPeer(const DeploymentDigest& d) {
  PeerDigest peer;
  for (uint64_t turn = 0; turn < d.entries.size(); ++turn) {
    messages::ComponentStatus s{};
    PutEntry(d, turn, s);
    TakeEntry(s, peer);
  }
  return peer;
}

TEST(DeploymentDigest, NamesEveryFileTheDeploymentLoadsRelativeToItsFolder) {
  const DeploymentDigest d = DigestOf(Installed("names"));
  std::vector<std::string> names;
  for (const DigestEntry& e : d.entries) names.push_back(e.name);
  for (const std::string& expected :
       {std::string("crest = ") + kVersion, std::string("the deploy file"),
        std::string("params/plant_emulator.yaml"), std::string("params/reset_controller.yaml"),
        std::string("params/frequency_identifier.yaml"),
        // named by the emulator's and the controller's parameters
        std::string("designs/paper_table1.yaml"), std::string("qos/fastdds.xml"),
        std::string("qos/cyclonedds.xml")})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  EXPECT_EQ(names[0].rfind("crest = ", 0), 0u);
  EXPECT_NE(std::find_if(names.begin(), names.end(),
                         [](const std::string& n) {
                           return n.rfind("run = lockstep, 20000 Hz, 24000 samples, D 0", 0) == 0;
                         }),
            names.end());
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
}

TEST(DeploymentDigest, TheSameFolderInstalledInTwoPlacesHasOneDigest) {
  const DeploymentDigest a = DigestOf(Installed("a")), b = DigestOf(Installed("b"));
  EXPECT_EQ(a.whole, b.whole);
  ASSERT_EQ(a.entries.size(), b.entries.size());
  EXPECT_TRUE(Differences(a, AsPeer(b), "analysis").empty());
}

TEST(DeploymentDigest, AParameterFileChangedIsNamedWithBothFilesSha256) {
  const std::string here = Installed("here"), there = Installed("there");
  Edit(there + "/params/reset_controller.yaml", "amplitude_m: 1.0e-6", "amplitude_m: 2.0e-6");
  const DeploymentDigest a = DigestOf(here), b = DigestOf(there);
  EXPECT_NE(a.whole, b.whole);
  const std::vector<std::string> differs = Differences(a, AsPeer(b), "analysis");
  ASSERT_EQ(differs.size(), 1u);
  EXPECT_EQ(differs[0], "params/reset_controller.yaml differs: here " +
                            Sha256Sum(here + "/params/reset_controller.yaml") +
                            ", on host analysis " +
                            Sha256Sum(there + "/params/reset_controller.yaml"));
}

TEST(DeploymentDigest, AFileAParameterFileNamesChangedIsNamedToo) {
  const std::string here = Installed("design_here"), there = Installed("design_there");
  std::ofstream(there + "/designs/paper_table1.yaml", std::ios::app) << "# edited\n";
  const std::vector<std::string> differs =
      Differences(DigestOf(here), AsPeer(DigestOf(there)), "analysis");
  ASSERT_EQ(differs.size(), 1u);
  EXPECT_EQ(differs[0].rfind("designs/paper_table1.yaml differs: here " +
                                 Sha256Sum(here + "/designs/paper_table1.yaml"),
                             0),
            0u)
      << differs[0];
}

TEST(DeploymentDigest, ARunLengthGivenOnOneCommandLineIsNamedWithBothValues) {
  const std::string here = Installed("run");
  const std::vector<std::string> differs =
      Differences(DigestOf(here, 24000), AsPeer(DigestOf(here, 6000)), "analysis");
  ASSERT_EQ(differs.size(), 1u);
  EXPECT_NE(differs[0].find("run differs: here lockstep, 20000 Hz, 24000 samples"),
            std::string::npos)
      << differs[0];
  EXPECT_NE(differs[0].find("on host analysis lockstep, 20000 Hz, 6000 samples"), std::string::npos)
      << differs[0];
}

TEST(DeploymentDigest, TheDifferenceIsKnownOnceItsEntryArrivedAndAMissingFileOnceAllDid) {
  const std::string here = Installed("turns_here"), there = Installed("turns_there");
  Edit(there + "/params/reset_controller.yaml", "amplitude_m: 1.0e-6", "amplitude_m: 2.0e-6");
  const DeploymentDigest a = DigestOf(here), b = DigestOf(there);
  size_t differing = 0;
  while (b.entries[differing].name != "params/reset_controller.yaml") ++differing;
  PeerDigest peer;
  for (uint64_t turn = 0; turn < b.entries.size(); ++turn) {
    messages::ComponentStatus s{};
    PutEntry(b, turn, s);
    TakeEntry(s, peer);
    EXPECT_EQ(Differences(a, peer, "analysis").size(), turn >= differing ? 1u : 0u) << turn;
    EXPECT_EQ(peer.Complete(), turn + 1 == b.entries.size());
  }
  // A file only this host's parameters name: known once every entry of the peer's arrived.
  const std::string extra = here + "/params/extra.csv";
  std::ofstream(extra) << "1,2\n";
  std::ofstream(here + "/params/frequency_identifier.yaml", std::ios::app)
      << "# plant: extra.csv\nnote: extra.csv\n";
  PeerDigest partial = AsPeer(DigestOf(there));
  const std::vector<std::string> differs = Differences(DigestOf(here), partial, "analysis");
  EXPECT_NE(std::find(differs.begin(), differs.end(),
                      "params/extra.csv: on this host only (host analysis has no such file)"),
            differs.end());
}

}  // namespace
}  // namespace crest::runtime
