// Fast DDS and Cyclone DDS on the wire: for every topic type, a Fast DDS writer reaches a Cyclone
// reader and the reverse, with identical field values. Both participants live in this process and
// talk over UDP on loopback (shared memory never crosses vendors), so every sample is serialized
// (XCDR1, @final) by one vendor and deserialized by the other.
#include <gtest/gtest.h>

#include "support/bus_helpers.hpp"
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

}  // namespace
}  // namespace crest::transport
