// deploy/qos/fastdds.xml and deploy/qos/cyclonedds.xml say the same thing: each is loaded by its
// vendor's path (Fast DDS's own profile parser; crest's DDS-XML reader for Cyclone and memory) and
// the resulting policies must be identical per topic class, in both modes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/errors.hpp"
#include "support/bus_helpers.hpp"
#include "transport/bus.hpp"
#include "transport/qos_xml.hpp"

namespace crest::transport {
namespace {

using namespace std::chrono_literals;

TEST(QosFiles, BothVendorsLoadTheSameSemanticsPerClass) {
  int domain = 130;
  for (Mode mode : {Mode::kLockstep, Mode::kRealtime}) {
    auto fast = Bus::Create(test::LoopbackOptions("fastdds", domain, mode));
    auto cyclone = Bus::Create(test::LoopbackOptions("cyclonedds", domain + 1, mode));
    auto memory = Bus::Create(test::LoopbackOptions("memory", domain, mode));
    domain += 2;
    for (TopicClass c : {TopicClass::kSamples, TopicClass::kConfiguration, TopicClass::kTelemetry,
                         TopicClass::kHealth}) {
      SCOPED_TRACE(ProfileName(c, mode));
      EXPECT_EQ(fast->Qos(c), cyclone->Qos(c))
          << fast->Qos(c).Describe() << " vs " << cyclone->Qos(c).Describe();
      EXPECT_EQ(memory->Qos(c), cyclone->Qos(c));
    }
  }
}

TEST(QosFiles, TheClassesHaveTheDesignedSemantics) {
  const QosTable rt = LoadDdsXmlQos(DefaultQosDir() / "cyclonedds.xml", Mode::kRealtime);
  const QosTable ls = LoadDdsXmlQos(DefaultQosDir() / "cyclonedds.xml", Mode::kLockstep);
  EXPECT_FALSE(rt.at(TopicClass::kSamples).reliable);
  EXPECT_EQ(rt.at(TopicClass::kSamples).depth, 1);
  EXPECT_TRUE(rt.at(TopicClass::kSamples).deadline.has_value());
  EXPECT_TRUE(ls.at(TopicClass::kSamples).reliable);
  EXPECT_TRUE(ls.at(TopicClass::kSamples).keep_all);
  EXPECT_GT(ls.at(TopicClass::kSamples).max_samples, 0);  // bounded KEEP_ALL
  EXPECT_FALSE(ls.at(TopicClass::kSamples).deadline.has_value());
  const QosPolicy config = rt.at(TopicClass::kConfiguration);
  EXPECT_TRUE(config.reliable && config.transient_local && !config.keep_all && config.depth == 1);
  EXPECT_TRUE(rt.at(TopicClass::kTelemetry).reliable);
  const QosPolicy health = rt.at(TopicClass::kHealth);
  EXPECT_FALSE(health.reliable);
  ASSERT_TRUE(health.liveliness_lease && health.deadline);
  EXPECT_GT(*health.liveliness_lease, *health.deadline);  // lease >> status period
  // Every process writes component_status (one keyless instance): the reader must hold a burst.
  EXPECT_GE(health.depth, 32);
}

std::filesystem::path WriteTemp(const std::string& name, const std::string& text) {
  const auto path =
      std::filesystem::temp_directory_path() / (name + std::to_string(::getpid()) + ".xml");
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& xml) {
  const auto path = WriteTemp("qos", xml);
  std::string e = "no error";
  try {
    LoadDdsXmlQos(path, Mode::kRealtime);
  } catch (const InvalidSpec& x) {
    e = x.what();
  }
  std::filesystem::remove(path);
  return e;
}

TEST(QosFiles, MalformedFilesNameTheProblem) {
  EXPECT_NE(ErrorOf("<dds><qos_library name=\"crest\"></qos_library></dds>")
                .find("missing <qos_profile name=\"samples.lockstep\">"),
            std::string::npos);
  EXPECT_NE(ErrorOf("<dds>").find("cannot be read as XML"), std::string::npos);
  std::ifstream in(DefaultQosDir() / "cyclonedds.xml");
  std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string unknown = good;
  unknown.replace(unknown.find("<deadline>"), 10, "<lifespan/><deadline>");
  EXPECT_NE(ErrorOf(unknown).find("unknown QoS element <lifespan>"), std::string::npos)
      << ErrorOf(unknown);
  std::string differ = good;
  const auto reader = differ.find("<datareader_qos>");
  differ.replace(differ.find("RELIABLE_RELIABILITY_QOS", reader), 24,
                 "BEST_EFFORT_RELIABILITY_QOS");
  EXPECT_NE(ErrorOf(differ).find("differ"), std::string::npos) << ErrorOf(differ);
}

}  // namespace
}  // namespace crest::transport
