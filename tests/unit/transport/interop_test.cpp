// Fast DDS and Cyclone DDS on the wire: for every topic type, a Fast DDS writer reaches a Cyclone
// reader and the reverse, with identical field values. Both participants live in this process and
// talk over UDP on loopback (shared memory never crosses vendors), so every sample is serialized
// (XCDR1, @final) by one vendor and deserialized by the other.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "common/errors.hpp"
#include "support/bus_helpers.hpp"
#include "support/run_command.hpp"
#include "transport/bus.hpp"

namespace crest::transport {
namespace {

using namespace std::chrono_literals;

template <typename T>
T Valid(uint64_t seed) {
  T m = test::FilledMessage<T>(seed);
  if constexpr (std::is_same_v<T, messages::LoopSignals>) m.count = 100, m.reset.fill(1);
  if constexpr (std::is_same_v<T, messages::ExcitationPlan>)
    m.kind = messages::PlanKind::kMultisine, m.lines = 256,
    m.sweep_law = messages::SweepLaw::kLogarithmic;
  if constexpr (std::is_same_v<T, messages::ControllerConfig>)
    m.kind = messages::ConfigKind::kControllerFile, m.document = std::string(20000, 'c');
  if constexpr (std::is_same_v<T, messages::ConfigStatus>)
    m.state = messages::ConfigState::kRejected, m.reason.back() = '\0';
  if constexpr (std::is_same_v<T, messages::ComponentStatus>)
    m.state = messages::ComponentState::kFailed, m.name.back() = '\0', m.last_error.back() = '\0';
  if constexpr (std::is_same_v<T, messages::FrequencyResponse>) m.coherence = 0.5;
  return m;
}

class Interop : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(Interop, EveryTypeCrossesWithIdenticalFields) {
  const auto [writer_vendor, reader_vendor] = GetParam();
  const int domain = writer_vendor == "fastdds" ? 120 : 121;
  auto writer_bus = Bus::Create(test::LoopbackOptions(writer_vendor, domain));
  auto reader_bus = Bus::Create(test::LoopbackOptions(reader_vendor, domain));
  int checked = 0;
  auto check = [&](auto tag) {
    using T = decltype(tag);
    const std::string topic = "interop_" + std::string(MessageTraits<T>::kTypeName);
    auto sub = reader_bus->CreateSubscriber<T>(topic);
    auto pub = writer_bus->CreatePublisher<T>(topic);
    ASSERT_TRUE(test::WaitUntil([&] {
      return pub.matched_readers() > 0 && sub.matched_writers() > 0;
    })) << MessageTraits<T>::kTypeName
        << ": " << writer_vendor << " writer never matched a " << reader_vendor << " reader";
    const T sent = Valid<T>(static_cast<uint64_t>(checked) + 3);
    ASSERT_EQ(Validate(sent), nullptr);
    ASSERT_TRUE(pub.Write(sent));
    // Across vendors a reliable reader that has only just matched may drop the first DATA (it came
    // before the writer's first HEARTBEAT; see Publisher::LinkCheck): the same sample again until
    // one arrives, for up to 10 s. What arrives must still be the sample, field for field.
    T got{};
    ReadStatus status = ReadStatus::kNone;
    for (int attempt = 0; attempt < 50 && status != ReadStatus::kNew; ++attempt) {
      status = sub.Wait(got, 200ms);
      if (status != ReadStatus::kNew) pub.Write(sent);
    }
    ASSERT_EQ(status, ReadStatus::kNew) << MessageTraits<T>::kTypeName;
    EXPECT_TRUE(got == sent) << MessageTraits<T>::kTypeName << " differs after " << writer_vendor
                             << " -> " << reader_vendor;
    EXPECT_EQ(sub.stats().invalid_dropped, 0u);
    ++checked;
  };
  std::apply([&](auto... m) { (check(m), ...); }, messages::AllMessageTypes{});
  EXPECT_EQ(checked, 11);
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, Interop,
    ::testing::Values(std::make_pair(std::string("fastdds"), std::string("cyclonedds")),
                      std::make_pair(std::string("cyclonedds"), std::string("fastdds"))),
    [](const auto& param_info) {
      return param_info.param.first + "_to_" + param_info.param.second;
    });

}  // namespace
}  // namespace crest::transport

namespace crest::transport {
namespace {

// The lockstep pattern: a burst of several samples in flight, then the answers; every sample must
// arrive, in order, across vendors (the plant emulator keeps d + 1 samples in flight).
class InteropBursts : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(InteropBursts, ReliableLockstepSamplesArriveCompleteAndInOrder) {
  const auto [writer_vendor, reader_vendor] = GetParam();
  const int domain =
      122 + (writer_vendor == "fastdds" ? 0 : 1) + (reader_vendor == "fastdds" ? 0 : 2);
  auto writer_bus = Bus::Create(test::LoopbackOptions(writer_vendor, domain));
  auto reader_bus = Bus::Create(test::LoopbackOptions(reader_vendor, domain));
  auto sub = reader_bus->CreateSubscriber<messages::DriveCommand>();
  auto pub = writer_bus->CreatePublisher<messages::DriveCommand>();
  ASSERT_TRUE(
      test::WaitUntil([&] { return pub.matched_readers() > 0 && sub.matched_writers() > 0; }));
  constexpr uint64_t kSamples = 6000, kBurst = 6;
  uint64_t next = 0;
  for (uint64_t k = 0; k < kSamples; k += kBurst) {
    for (uint64_t i = k; i < k + kBurst; ++i) {
      messages::DriveCommand d;
      d.k = i;
      d.command = static_cast<double>(i);
      d.flags = messages::DriveFlag::kValid;
      ASSERT_TRUE(pub.Write(d));
    }
    messages::DriveCommand got;
    while (next < k + kBurst) {
      ASSERT_EQ(sub.Wait(got, 5s), ReadStatus::kNew)
          << writer_vendor << " -> " << reader_vendor << ": sample " << next << " never arrived";
      ASSERT_EQ(got.k, next) << writer_vendor << " -> " << reader_vendor;
      ++next;
    }
  }
  EXPECT_EQ(sub.stats().sequence_gaps, 0u);
  // The writer goes only once the reader has acknowledged everything: Fast DDS 2.9's periodic
  // heartbeat, fired while its writer is being deleted, once spun in
  // StatefulWriter::add_gaps_for_holes_in_history_ with the writer's mutex held (CI of 3c5c6cb,
  // under ThreadSanitizer). With every sample acknowledged no heartbeat is due.
  EXPECT_TRUE(test::WaitUntil([&] { return pub.Acknowledged(); }))
      << writer_vendor << " -> " << reader_vendor << ": the last samples were never acknowledged";
}

// The start of a lockstep run: the writer proves the link (Publisher::LinkCheck) without waiting
// for the reader's side of the match, then writes at once; the reader gets every sample from the
// first on.
TEST_P(InteropBursts, AProvenLinkDeliversEverySampleFromTheFirst) {
  const auto [writer_vendor, reader_vendor] = GetParam();
  const int domain =
      126 + (writer_vendor == "fastdds" ? 0 : 1) + (reader_vendor == "fastdds" ? 0 : 2);
  auto writer_bus = Bus::Create(test::LoopbackOptions(writer_vendor, domain));
  auto reader_bus = Bus::Create(test::LoopbackOptions(reader_vendor, domain));
  auto pub = writer_bus->CreatePublisher<messages::DriveCommand>();
  auto sub = reader_bus->CreateSubscriber<messages::DriveCommand>();
  auto proven = pub.LinkCheck(1);
  ASSERT_TRUE(test::WaitUntil(proven))
      << writer_vendor << " -> " << reader_vendor << ": link never proven";
  for (uint64_t k = 0; k < 6; ++k) {
    messages::DriveCommand d;
    d.k = k;
    d.flags = messages::DriveFlag::kValid;
    ASSERT_TRUE(pub.Write(d));
  }
  messages::DriveCommand got;
  for (uint64_t k = 0; k < 6; ++k) {
    ASSERT_EQ(sub.Wait(got, 5s), ReadStatus::kNew)
        << writer_vendor << " -> " << reader_vendor << ": sample " << k;
    ASSERT_EQ(got.k, k) << writer_vendor << " -> " << reader_vendor;
  }
  EXPECT_EQ(sub.stats().sequence_gaps, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, InteropBursts,
    ::testing::Values(std::make_pair(std::string("fastdds"), std::string("cyclonedds")),
                      std::make_pair(std::string("cyclonedds"), std::string("fastdds")),
                      std::make_pair(std::string("fastdds"), std::string("fastdds")),
                      std::make_pair(std::string("cyclonedds"), std::string("cyclonedds"))),
    [](const auto& param_info) {
      return param_info.param.first + "_to_" + param_info.param.second;
    });

// Issue 37, item 2: a host whose QoS file asks for another durability (and reliability) than the
// others' hung until the timeout, silently: DDS does not match such a reader and writer. Each
// vendor reports the requested and offered incompatibilities, and the bus names them by topic,
// side and policy. Here a Cyclone DDS participant whose lockstep samples are best effort and
// transient-local meets one with the deploy folder's QoS (reliable, volatile) of either vendor:
// the reliable reader finds the best-effort writer short of RELIABILITY, the transient-local
// reader the volatile writer short of DURABILITY, and each writer finds the same.
class QosConflicts : public ::testing::TestWithParam<std::string> {};

TEST_P(QosConflicts, EachVendorNamesTheTopicTheSideAndThePolicyThatDoNotMatch) {
  const std::string dir = test::TempDir("qos_conflict_" + GetParam());
  std::filesystem::copy(CREST_SOURCE_DIR "/deploy/qos", dir,
                        std::filesystem::copy_options::recursive);
  std::ifstream in(dir + "/cyclonedds.xml");
  std::stringstream text;
  text << in.rdbuf();
  // Only the samples.lockstep profile: up to the next profile.
  std::string xml = text.str();
  const size_t from = xml.find("<qos_profile name=\"samples.lockstep\">");
  const size_t to = xml.find("</qos_profile>", from);
  ASSERT_NE(from, std::string::npos);
  std::string profile = xml.substr(from, to - from);
  profile = std::regex_replace(profile, std::regex("RELIABLE_RELIABILITY_QOS"),
                               "BEST_EFFORT_RELIABILITY_QOS");
  profile = std::regex_replace(profile, std::regex("VOLATILE_DURABILITY_QOS"),
                               "TRANSIENT_LOCAL_DURABILITY_QOS");
  xml.replace(from, to - from, profile);
  std::ofstream(dir + "/cyclonedds.xml") << xml;

  const int domain = GetParam() == "fastdds" ? 112 : 113;
  auto ours = Bus::Create(test::LoopbackOptions(GetParam(), domain));
  BusOptions other_options = test::LoopbackOptions("cyclonedds", domain);
  other_options.qos_dir = dir;
  auto other = Bus::Create(other_options);
  auto our_writer = ours->CreatePublisher<messages::EncoderCounts>("encoder_counts");
  auto our_reader = ours->CreateSubscriber<messages::EncoderCounts>("encoder_counts");
  auto other_writer = other->CreatePublisher<messages::EncoderCounts>("encoder_counts");
  auto other_reader = other->CreateSubscriber<messages::EncoderCounts>("encoder_counts");
  ASSERT_TRUE(test::WaitUntil([&] {
    return ours->QosConflicts().size() == 2 && other->QosConflicts().size() == 2;
  })) << ours->QosConflicts().size()
      << " and " << other->QosConflicts().size();
  auto find = [](const std::vector<QosConflict>& conflicts, bool reader) {
    for (const QosConflict& c : conflicts)
      if (c.reader == reader) return c;
    return QosConflict{};
  };
  const QosConflict our_read = find(ours->QosConflicts(), true),
                    our_write = find(ours->QosConflicts(), false),
                    other_read = find(other->QosConflicts(), true),
                    other_write = find(other->QosConflicts(), false);
  for (const QosConflict* c : {&our_read, &our_write, &other_read, &other_write}) {
    EXPECT_EQ(c->topic, "encoder_counts");
    EXPECT_EQ(c->count, 1u);
  }
  EXPECT_EQ(our_read.policy, "RELIABILITY");
  EXPECT_EQ(other_write.policy, "RELIABILITY");
  EXPECT_EQ(other_read.policy, "DURABILITY");
  EXPECT_EQ(our_write.policy, "DURABILITY");
  EXPECT_EQ(our_read.Describe(),
            "encoder_counts: a reader here requests RELIABILITY that a writer of the topic "
            "elsewhere does not match (1 incompatible match; DDS connects neither): the hosts' "
            "QoS files differ");
  // And nothing crossed: each reader matched its own participant's writer only.
  EXPECT_EQ(our_reader.matched_writers(), 1);
  EXPECT_EQ(other_reader.matched_writers(), 1);
}

INSTANTIATE_TEST_SUITE_P(Vendors, QosConflicts, ::testing::Values("fastdds", "cyclonedds"),
                         [](const auto& param_info) { return param_info.param; });

// Issue 37, item 5: an interface given as a subnet is this host's address in it, so one deploy
// file's network.interface serves every host of a lab ("192.168.10.0/24"); a subnet this host has
// no address in is refused, naming what it has.
class Subnets : public ::testing::TestWithParam<std::string> {};

TEST_P(Subnets, ASubnetIsThisHostsAddressInItAndOneItIsNotInIsRefused) {
  BusOptions o = test::LoopbackOptions(GetParam(), GetParam() == "fastdds" ? 119 : 122);
  o.network.interface = "127.0.0.0/8";
  auto a = Bus::Create(o), b = Bus::Create(o);
  EXPECT_EQ(a->options().network.interface, "127.0.0.1");
  auto pub = a->CreatePublisher<messages::EncoderCounts>("subnet_counts");
  auto sub = b->CreateSubscriber<messages::EncoderCounts>("subnet_counts");
  ASSERT_TRUE(test::WaitUntil([&] { return pub.matched_readers() == 1; }));
  messages::EncoderCounts sent = Valid<messages::EncoderCounts>(7), got{};
  ASSERT_TRUE(test::WaitUntil([&] {
    pub.Write(sent);
    return sub.Take(got) == ReadStatus::kNew;
  }));
  EXPECT_TRUE(got == sent);
  o.network.interface = "10.255.254.0/24";
  try {
    Bus::Create(o);
    ADD_FAILURE() << "a subnet this host has no address in was taken";
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("bus.network.interface = '10.255.254.0/24' is no IPv4 "
                                         "address, interface or subnet of this host (it has lo "
                                         "127.0.0.1"),
              std::string::npos)
        << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Vendors, Subnets, ::testing::Values("fastdds", "cyclonedds"),
                         [](const auto& param_info) { return param_info.param; });

}  // namespace
}  // namespace crest::transport
