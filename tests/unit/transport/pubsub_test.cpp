// The same publish/subscribe behaviour on every backend (memory, fastdds, cyclonedds).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <iostream>
#include <set>
#include <thread>

#include "common/errors.hpp"
#include "support/bus_helpers.hpp"
#include "transport/bus.hpp"

namespace crest::transport {
namespace {

using namespace std::chrono_literals;
using test::LoopbackOptions;
using test::WaitUntil;

// Each test case runs in its own process (ctest), possibly in parallel: each gets its own domain.
int Domain(const std::string& backend, int test) {
  const int base = backend == "memory" ? 0 : backend == "fastdds" ? 40 : 80;
  return base + test;
}

class PubSub : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<Bus> MakeBus(int test, Mode mode = Mode::kLockstep,
                               const std::string& partition = "crest") {
    BusOptions o = LoopbackOptions(GetParam(), Domain(GetParam(), test), mode);
    o.partition = partition;
    return Bus::Create(o);
  }
  template <typename T>
  void WaitMatched(const Publisher<T>& p, const Subscriber<T>& s) {
    ASSERT_TRUE(WaitUntil([&] { return p.matched_readers() > 0 && s.matched_writers() > 0; }))
        << "no match on " << GetParam();
  }
};

messages::Position At(uint64_t k, double x = 0.0) {
  messages::Position p;
  p.k = k;
  p.stamp_ns = static_cast<int64_t>(k) * 50000;
  p.position_m = x;
  p.flags = messages::PositionFlag::kValid;
  return p;
}

TEST_P(PubSub, OrderedDeliveryAndLossDetection) {
  auto bus = MakeBus(1);
  auto sub = bus->CreateSubscriber<messages::Position>();
  auto pub = bus->CreatePublisher<messages::Position>();
  WaitMatched(pub, sub);
  for (uint64_t k = 0; k < 20; ++k) {
    if (k == 7) continue;
    ASSERT_TRUE(pub.Write(At(k, 1e-6 * static_cast<double>(k))));
  }
  std::vector<uint64_t> got;
  messages::Position p;
  while (got.size() < 19 && sub.Wait(p, 5s) == ReadStatus::kNew) got.push_back(p.k);
  ASSERT_EQ(got.size(), 19u);
  for (size_t i = 1; i < got.size(); ++i) EXPECT_GT(got[i], got[i - 1]);
  EXPECT_EQ(sub.stats().sequence_gaps, 1u);
  EXPECT_EQ(sub.stats().accepted, 19u);
  EXPECT_EQ(p.position_m, 1e-6 * 19.0);
  // Nothing new: the last sample again, marked stale.
  EXPECT_EQ(sub.Take(p), ReadStatus::kStale);
  EXPECT_EQ(p.k, 19u);
  EXPECT_EQ(sub.stats().stale_reads, 1u);
}

TEST_P(PubSub, RegressionsAndInvalidMessagesAreDroppedAndCounted) {
  auto bus = MakeBus(2);
  auto sub = bus->CreateSubscriber<messages::Position>();
  auto pub = bus->CreatePublisher<messages::Position>();
  WaitMatched(pub, sub);
  pub.Write(At(5));
  pub.Write(At(3));       // regression
  pub.Write(At(6, NAN));  // invalid
  pub.Write(At(7));
  std::vector<uint64_t> got;
  messages::Position p;
  ASSERT_TRUE(WaitUntil([&] {
    while (sub.Take(p) == ReadStatus::kNew) got.push_back(p.k);
    return sub.stats().received == 4;
  }));
  EXPECT_EQ(got, (std::vector<uint64_t>{5, 7}));
  EXPECT_EQ(sub.stats().regressions_dropped, 1u);
  EXPECT_EQ(sub.stats().invalid_dropped, 1u);
  EXPECT_STREQ(sub.stats().last_invalid, "position_m is not finite");
  EXPECT_EQ(sub.stats().sequence_gaps, 1u);  // 6 never arrived valid
}

TEST_P(PubSub, NothingYetIsNoneAndWaitTimesOut) {
  auto bus = MakeBus(3);
  auto sub = bus->CreateSubscriber<messages::DriveCommand>();
  messages::DriveCommand d;
  d.command = 42.0;
  EXPECT_EQ(sub.Take(d), ReadStatus::kNone);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(sub.Wait(d, 50ms), ReadStatus::kNone);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 45ms);
  EXPECT_EQ(d.command, 42.0);  // untouched
}

TEST_P(PubSub, AnotherDomainOrPartitionReceivesNothing) {
  auto bus = MakeBus(4);
  auto other_domain = MakeBus(5);
  auto other_partition = MakeBus(4, Mode::kLockstep, "elsewhere");
  auto same = bus->CreateSubscriber<messages::Position>();
  auto a = other_domain->CreateSubscriber<messages::Position>();
  auto b = other_partition->CreateSubscriber<messages::Position>();
  auto pub = bus->CreatePublisher<messages::Position>();
  WaitMatched(pub, same);
  std::this_thread::sleep_for(300ms);  // time to match wrongly, were it going to
  EXPECT_EQ(pub.matched_readers(), 1);
  for (uint64_t k = 0; k < 10; ++k) pub.Write(At(k));
  messages::Position p;
  ASSERT_TRUE(WaitUntil([&] { return same.Take(p) == ReadStatus::kNew && p.k == 9; }) || p.k == 9);
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(a.Take(p), ReadStatus::kNone);
  EXPECT_EQ(b.Take(p), ReadStatus::kNone);
  EXPECT_EQ(a.stats().received, 0u);
  EXPECT_EQ(b.stats().received, 0u);
}

TEST_P(PubSub, LateJoiningReaderGetsTheCurrentConfiguration) {
  auto bus = MakeBus(6);
  auto pub = bus->CreatePublisher<messages::ControllerConfig>();
  messages::ControllerConfig c;
  c.kind = messages::ConfigKind::kFractions;
  c.gamma = 0.5;
  for (uint64_t k = 1; k <= 3; ++k) {
    c.k = k;
    c.config_id = static_cast<uint32_t>(k);
    c.p = 0.25 * static_cast<double>(k);
    pub.Write(c);
  }
  // A reader that joins after the last write (KEEP_LAST 1, TRANSIENT_LOCAL).
  auto late_bus = MakeBus(6);
  auto sub = late_bus->CreateSubscriber<messages::ControllerConfig>();
  messages::ControllerConfig got;
  ASSERT_EQ(sub.Wait(got, 10s), ReadStatus::kNew);
  EXPECT_EQ(got.config_id, 3u);
  EXPECT_EQ(got.p, 0.75);
  EXPECT_EQ(sub.Wait(got, 300ms), ReadStatus::kStale);  // only the current value
}

TEST_P(PubSub, DeadlineMissIsReported) {
  BusOptions o = LoopbackOptions(GetParam(), Domain(GetParam(), 7), Mode::kRealtime);
  // Deadline 2 periods = 100 ms: samples 5 ms apart keep it even when a loaded machine oversleeps
  // (at 20 ms it once missed under 3 busy loops on 2 cores).
  o.sample_rate_hz = 20.0;
  o.deadline_periods = 2;
  auto bus = Bus::Create(o);
  EXPECT_EQ(bus->Qos(TopicClass::kSamples).deadline, std::chrono::nanoseconds(100ms));
  auto sub = bus->CreateSubscriber<messages::Position>();
  auto pub = bus->CreatePublisher<messages::Position>();
  WaitMatched(pub, sub);
  messages::Position p;
  for (uint64_t k = 0; k < 5; ++k) {
    pub.Write(At(k));
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(WaitUntil([&] {
    sub.Take(p);
    return p.k == 4;
  }));
  EXPECT_EQ(sub.stats().deadline_missed, 0u);
  // The writer falls silent: at least 3 deadlines pass.
  std::this_thread::sleep_for(300ms);
  EXPECT_TRUE(WaitUntil([&] { return sub.stats().deadline_missed >= 3; }, 3000ms))
      << "missed " << sub.stats().deadline_missed;
}

TEST_P(PubSub, EveryMessageTypeArrivesFieldForField) {
  auto bus = MakeBus(8);
  auto check = [&](auto tag) {
    using T = decltype(tag);
    auto sub = bus->CreateSubscriber<T>("roundtrip_" + std::string(MessageTraits<T>::kTypeName));
    auto pub = bus->CreatePublisher<T>("roundtrip_" + std::string(MessageTraits<T>::kTypeName));
    WaitMatched(pub, sub);
    T sent = test::FilledMessage<T>(11);
    if constexpr (std::is_same_v<T, messages::LoopSignals>) sent.count = 100, sent.reset.fill(1);
    if constexpr (std::is_same_v<T, messages::ExcitationPlan>)
      sent.kind = messages::PlanKind::kSteppedSine, sent.lines = 256,
      sent.sweep_law = messages::SweepLaw::kLogarithmic;
    if constexpr (std::is_same_v<T, messages::ControllerConfig>)
      sent.kind = messages::ConfigKind::kControllerFile;
    if constexpr (std::is_same_v<T, messages::ConfigStatus>)
      sent.state = messages::ConfigState::kAccepted, sent.reason.back() = '\0';
    if constexpr (std::is_same_v<T, messages::ComponentStatus>)
      sent.state = messages::ComponentState::kRunning, sent.name.back() = '\0',
      sent.last_error.back() = '\0';
    if constexpr (std::is_same_v<T, messages::FrequencyResponse>) sent.coherence = 0.97;
    ASSERT_EQ(Validate(sent), nullptr) << MessageTraits<T>::kTypeName;
    ASSERT_TRUE(pub.Write(sent));
    T got{};
    ASSERT_EQ(sub.Wait(got, 10s), ReadStatus::kNew) << MessageTraits<T>::kTypeName;
    EXPECT_TRUE(got == sent) << MessageTraits<T>::kTypeName;
  };
  std::apply([&](auto... m) { (check(m), ...); }, messages::AllMessageTypes{});
}

TEST_P(PubSub, DataCallbackRunsOnArrivalAndCanBeRemovedWhileDataFlows) {
  auto bus = MakeBus(9);
  auto sub = bus->CreateSubscriber<messages::Position>();
  auto pub = bus->CreatePublisher<messages::Position>();
  WaitMatched(pub, sub);
  std::atomic<int> taken{0};
  messages::Position p;
  sub.SetDataCallback([&] {
    while (sub.Take(p) == ReadStatus::kNew) ++taken;
  });
  for (uint64_t k = 0; k < 50; ++k) pub.Write(At(k));
  EXPECT_TRUE(WaitUntil([&] { return taken == 50; })) << taken;
  // Removing the callback while a writer keeps going must be safe (it waits for a running one).
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (uint64_t k = 50; !stop; ++k) {
      pub.Write(At(k));
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
  });
  std::this_thread::sleep_for(20ms);
  sub.SetDataCallback({});
  const int after_removal = taken;
  std::this_thread::sleep_for(50ms);
  stop = true;
  writer.join();
  EXPECT_EQ(taken, after_removal);  // no callback after removal
  EXPECT_GT(after_removal, 50);
}

TEST_P(PubSub, IndicesBeyondTheRunAndWritersThatJoinLateAreDroppedAndCounted) {
  auto bus = MakeBus(12);
  auto sub = bus->CreateSubscriber<messages::Position>();
  sub.SetIndexEnd(100);  // a run of 100 samples
  auto pub = bus->CreatePublisher<messages::Position>();
  WaitMatched(pub, sub);
  pub.Write(At(UINT64_MAX - 1));  // forged: before the order check, so 5 is not a "regression"
  pub.Write(At(5));
  std::vector<uint64_t> got;
  messages::Position p;
  ASSERT_TRUE(WaitUntil([&] {
    while (sub.Take(p) == ReadStatus::kNew) got.push_back(p.k);
    return sub.stats().received == 2;
  }));
  EXPECT_EQ(got, (std::vector<uint64_t>{5}));
  EXPECT_EQ(sub.stats().window_dropped, 1u);
  EXPECT_EQ(sub.stats().regressions_dropped, 0u);
  if (GetParam() == "memory") return;  // in-process writers are all this process's own
  sub.gate()->Limit(1);                // the run starts: the one writer heard so far
  auto other = MakeBus(12);
  auto intruder = other->CreatePublisher<messages::Position>();
  ASSERT_TRUE(WaitUntil([&] { return intruder.matched_readers() > 0; }));
  intruder.Write(At(6));
  pub.Write(At(7));
  ASSERT_TRUE(WaitUntil([&] {
    while (sub.Take(p) == ReadStatus::kNew) got.push_back(p.k);
    return sub.stats().received == 4;
  }));
  EXPECT_EQ(got, (std::vector<uint64_t>{5, 7}));
  EXPECT_EQ(sub.stats().foreign_dropped, 1u);
}

INSTANTIATE_TEST_SUITE_P(Backends, PubSub, ::testing::ValuesIn(Bus::Backends()),
                         [](const auto& param_info) { return param_info.param; });

TEST_P(PubSub, ALinkCheckProbesOnceReadersMatchAndTheProbeNeverReachesTheReader) {
  auto bus = MakeBus(10);
  auto pub = bus->CreatePublisher<messages::Position>();
  auto check = pub.LinkCheck(1);
  // No reader yet: nothing is written and the link is not proven.
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(check());
  auto sub = bus->CreateSubscriber<messages::Position>();
  int calls = 0;
  ASSERT_TRUE(WaitUntil([&] {
    ++calls;
    return check();
  })) << "the probe was never acknowledged on "
      << GetParam();
  ASSERT_GE(calls, 2);  // the first call wrote a probe, a later one found it acknowledged
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(check());  // proven stays proven (and probes go on)
  ASSERT_TRUE(pub.Write(At(0, 1e-9)));
  messages::Position p;
  ASSERT_EQ(sub.Wait(p, 5s), ReadStatus::kNew);
  EXPECT_EQ(p.k, 0u);  // the probes came first and were dropped
  EXPECT_EQ(p.position_m, 1e-9);
  EXPECT_GE(sub.stats().received, 3u);  // probes (one in flight at a time), then the sample
  EXPECT_EQ(sub.stats().accepted, 1u);
  EXPECT_EQ(
      sub.stats().invalid_dropped + sub.stats().regressions_dropped + sub.stats().sequence_gaps,
      0u);
  EXPECT_EQ(sub.Take(p), ReadStatus::kStale);
}

// The start of a realtime run with a stray writer already there, sending data from before the
// start on (as one following the stage clock would, quicker than the deployment's own writer).
// The deployment's writer probes again and again (best effort: any one probe may be lost, or
// replaced in the KEEP_LAST 1 cache by the stray's data before it is taken); the host drains the
// reader until it heard a probe. From then on the stray's data is never taken, before the start
// or after, and every sample of the deployment's writer is.
TEST_P(PubSub, ARealtimeReaderAdmitsOnlyTheWriterItHeardProbeNeverAQuickerStrayOne) {
  if (GetParam() == "memory") GTEST_SKIP() << "in-process writers are all this process's own";
  auto bus = MakeBus(13, Mode::kRealtime);
  auto sub = bus->CreateSubscriber<messages::Position>();
  sub.gate()->RequireProbes();
  auto drain = sub.PreRunDrain();
  auto other = MakeBus(13, Mode::kRealtime);
  auto stray = other->CreatePublisher<messages::Position>();
  ASSERT_TRUE(WaitUntil([&] { return stray.matched_readers() > 0 && sub.matched_writers() > 0; }));
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> stray_writes{0};
  std::thread quick([&] {  // 2 kHz of forged data, before the start and after
    for (uint64_t k = 0; !stop; ++k) {
      stray.Write(At(k, 7.5));
      stray_writes.fetch_add(1);
      std::this_thread::sleep_for(500us);
    }
  });
  // It was first: its data before the start is dropped and counted.
  ASSERT_TRUE(WaitUntil([&] {
    drain();
    return stray_writes > 100 && sub.stats().foreign_dropped > 0;
  }));
  auto own = bus->CreatePublisher<messages::Position>();
  auto probe = own.LinkCheck(1);
  int probes = 0;
  ASSERT_TRUE(WaitUntil([&] {
    ++probes;
    probe();
    drain();
    return sub.gate()->heard() >= 1 && sub.matched_writers() == 2;
  })) << "the probes were never heard on "
      << GetParam();
  sub.gate()->Limit(1);  // the run starts
  EXPECT_EQ(sub.gate()->heard(), 1);
  const uint64_t dropped_before = sub.stats().foreign_dropped;
  EXPECT_EQ(sub.stats().accepted, 0u);
  std::vector<uint64_t> got;
  messages::Position p;
  for (uint64_t k = 0; k < 50; ++k) {
    ASSERT_TRUE(own.Write(At(k, 1e-9)));
    const auto until = std::chrono::steady_clock::now() + 2ms;
    while (std::chrono::steady_clock::now() < until)
      if (sub.Take(p) == ReadStatus::kNew) {
        EXPECT_EQ(p.position_m, 1e-9) << p.k;  // never the stray's 7.5
        got.push_back(p.k);
      }
  }
  stop = true;
  quick.join();
  EXPECT_GE(got.size(), 40u);  // best effort on loopback: nearly all (the stray's traffic too)
  EXPECT_GT(sub.stats().foreign_dropped, dropped_before);
  std::cout << GetParam() << ": " << probes << " probe calls until heard, "
            << sub.stats().foreign_dropped << " stray samples dropped, " << got.size()
            << " of 50 own taken\n";
}

// component_status is written by every process of a deployment at about the same moment: none of
// a burst from several writers may be lost to another (the start barrier waits for each name).
TEST_P(PubSub, StatusesOfSeveralWritersAtOnceAreAllRead) {
  auto bus = MakeBus(11);
  auto sub = bus->CreateSubscriber<messages::ComponentStatus>();
  std::vector<Publisher<messages::ComponentStatus>> pubs;
  for (int i = 0; i < 6; ++i) pubs.push_back(bus->CreatePublisher<messages::ComponentStatus>());
  ASSERT_TRUE(WaitUntil([&] {
    return sub.matched_writers() == 6 && std::all_of(pubs.begin(), pubs.end(), [](const auto& p) {
             return p.matched_readers() == 1;
           });
  }));
  std::set<std::string> names;
  for (int round = 0; round < 3 && names.size() < 6;
       ++round) {  // best effort: a datagram may be lost
    for (int i = 0; i < 6; ++i) {
      messages::ComponentStatus s{};
      s.k = static_cast<uint64_t>(round + 1);
      messages::SetText(s.name, "component" + std::to_string(i));
      ASSERT_TRUE(pubs[static_cast<size_t>(i)].Write(s));
    }
    std::this_thread::sleep_for(50ms);  // the reader polls after the burst, as the host does
    messages::ComponentStatus got;
    while (sub.Take(got) == ReadStatus::kNew) names.insert(messages::Text(got.name));
  }
  EXPECT_EQ(names.size(), 6u);
}

// The watchdog every backend's reader keeps (no DDS deadline on any entity): one miss for each full
// period without a sample, counted from the last arrival, as DDS's requested-deadline-missed total.
TEST(DeadlineWatch, CountsFullPeriodsWithoutASampleFromTheLastArrival) {
  using std::chrono::nanoseconds;
  const auto t0 = DeadlineWatch::Clock::time_point(std::chrono::seconds(100));
  const nanoseconds d(250000);  // 4 periods at 16 kHz
  DeadlineWatch w(d);
  EXPECT_EQ(w.Missed(t0 + 10 * d), 0u);  // nothing before the first sample
  w.Arrived(t0);
  EXPECT_EQ(w.Missed(t0 + d), 0u);  // exactly one period: not yet a miss
  EXPECT_EQ(w.Missed(t0 + d + nanoseconds(1)), 1u);
  EXPECT_EQ(w.Missed(t0 + 3 * d), 2u);
  EXPECT_EQ(w.Missed(t0 + 3 * d + nanoseconds(1)), 3u);
  w.Arrived(t0 + 3 * d + d / 2);  // the writer is back: the 3 stay, the count starts again
  EXPECT_EQ(w.Missed(t0 + 4 * d + d / 2), 3u);
  EXPECT_EQ(w.Missed(t0 + 6 * d), 5u);  // 2.5 periods since the last: 2 more
  w.Arrived(t0 + 4 * d);                // samples within a period add nothing
  EXPECT_EQ(w.Missed(t0 + 4 * d), 3u);
  EXPECT_EQ(w.Missed(t0 + 3 * d), 3u);  // a clock read before the last arrival adds nothing
  DeadlineWatch none(std::nullopt);     // no deadline: never a miss
  none.Arrived(t0);
  EXPECT_EQ(none.Missed(t0 + std::chrono::hours(1)), 0u);
}

TEST(Bus, BadOptionsAreClearErrors) {
  BusOptions o;
  o.backend = "zeromq";
  EXPECT_THROW(Bus::Create(o), InvalidSpec);
  o.backend = "memory";
  o.domain_id = 400;
  EXPECT_THROW(Bus::Create(o), InvalidSpec);
  o.domain_id = 1;
  o.qos_dir = "/nonexistent";
  try {
    Bus::Create(o);
    FAIL();
  } catch (const InvalidSpec& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cyclonedds.xml"), std::string::npos)
        << e.what();
  }
}

TEST(Bus, AllThreeBackendsAreBuilt) {
  EXPECT_EQ(Bus::Backends(), (std::vector<std::string>{"memory", "fastdds", "cyclonedds"}));
}

}  // namespace
}  // namespace crest::transport
