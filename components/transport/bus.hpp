#pragma once
// The crest transport: typed publishers and subscribers over plain message structs, with three
// interchangeable backends chosen at run time.
//
//   memory      in-process, for composed deployments and tests
//   fastdds     eProsima Fast DDS 2.9
//   cyclonedds  Eclipse Cyclone DDS 0.10
//
// Nothing read from the wire is trusted: a subscriber drops and counts messages that fail
// Validate (non-finite values, bad sizes), messages whose sample index goes backwards, and counts
// gaps in the sample index. Reads say whether data is new, stale or missing (never silently
// reused). No vendor type appears here.

#include <array>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "security/security.hpp"
#include "transport/backend.hpp"
#include "transport/validation.hpp"

namespace crest::transport {

enum class ReadStatus {
  kNew,    // a sample not read before
  kStale,  // nothing new since the last kNew; out holds that sample again
  kNone,   // nothing received yet; out untouched
};

struct NetworkOptions {
  // Address, interface name or subnet the DDS backends use ("lo", "127.0.0.1", "eth0",
  // "192.168.10.0/24": this host's address in that subnet, so one value serves every host).
  std::string interface = "lo";
  // Unicast discovery peers (addresses); empty with multicast means multicast discovery only.
  std::vector<std::string> peers{"127.0.0.1"};
  bool multicast = false;
  // Fast DDS shared memory between Fast DDS processes on one host (never crosses vendors).
  bool shared_memory = true;
};

// Why network cannot be used: the first peer that is not an IPv4 address (both backends take
// peers as IPv4 addresses: "999.1.1.1" would have Cyclone try to resolve it for a minute), an
// interface that is neither an IPv4 address nor an interface name; "" when it can. The message
// names the key under the network map ("peers[1] = 999.1.1.1 is not an IPv4 address"). Syntax
// only, the same on every host; LocalInterfaceAddress says what this host has.
std::string NetworkProblem(const NetworkOptions& network);

// The IPv4 address of interface on this host (an address one of its interfaces holds, an
// interface's name, or a subnet "A.B.C.D/N" one of its addresses is in), else nullopt.
std::optional<std::string> LocalInterfaceAddress(const std::string& interface);

// This host's IPv4 interfaces as "lo 127.0.0.1, eth0 10.0.0.2", for messages.
std::string LocalInterfacesText();

// "" when this host has interface (LocalInterfaceAddress), else "'eth9' is no IPv4 address or
// interface of this host (it has lo 127.0.0.1, ...)" for the caller to put its key before.
std::string LocalInterfaceProblem(const std::string& interface);

struct BusOptions {
  std::string backend = "memory";  // memory | fastdds | cyclonedds
  int domain_id = 0;
  std::string partition = "crest";
  // Folder holding fastdds.xml and cyclonedds.xml (deploy/qos).
  std::filesystem::path qos_dir;
  Mode mode = Mode::kLockstep;
  // Realtime samples deadline = deadline_periods / sample_rate_hz (a watchdog).
  double sample_rate_hz = 20000.0;
  int deadline_periods = 4;
  std::string participant_name = "crest";
  NetworkOptions network;
  // DDS-Security: the participant's identity, CA, governance and permissions (checked before by
  // security::CheckIdentity); empty: unsecured. The memory bus ignores it.
  std::optional<security::IdentityFiles> security;
};

// The realtime samples deadline: deadline_periods sample periods (the period of each reader's
// DeadlineWatch; every backend's QoS table takes it in realtime mode).
inline std::chrono::nanoseconds RealtimeSamplesDeadline(const BusOptions& o) {
  return std::chrono::nanoseconds(
      static_cast<long long>(1e9 * o.deadline_periods / o.sample_rate_hz));
}

// Counters of one subscriber: a snapshot (Subscriber::stats()), safe to take on any thread.
struct SubscriberStats {
  uint64_t received = 0;             // messages taken from the backend
  uint64_t accepted = 0;             // handed to the caller as kNew
  uint64_t invalid_dropped = 0;      // failed Validate
  uint64_t regressions_dropped = 0;  // sample index not beyond the last accepted
  uint64_t window_dropped = 0;       // sample index at or beyond the run's end (SetIndexEnd)
  uint64_t foreign_dropped = 0;      // from a writer that is not the deployment's (WriterGate)
  uint64_t sequence_gaps = 0;        // samples missing between accepted messages
  uint64_t stale_reads = 0;          // reads that returned kStale
  uint64_t deadline_missed = 0;      // from the backend's deadline watchdog
  uint64_t liveliness_lost = 0;
  const char* last_invalid = nullptr;  // why the last invalid message was dropped
};

class Bus;

// Which writers a subscriber takes samples from. Before the run starts the first kMaxWriters
// distinct writers heard are remembered; Limit(n <= kMaxWriters) at the start admits from then on
// the first n distinct writers only: the deployment's, matched and heard before the start. A writer
// that joins later (a second deployment, a forger) is never heard; its samples are dropped and
// counted. With RequireProbes (a sample stream between processes: each of its writers proves its
// link with probes, Publisher::LinkCheck) only a link probe makes a writer known: a writer that
// sends data without having probed is never admitted, whenever it comes, so a stray writer that is
// quicker than the deployment's own (one following the stage clock) cannot take its place in the
// gate, and once limited no new writer is heard at all. Admit runs on the reading thread only;
// RequireProbes before the first Admit; Limit on another thread before the first sample of the run;
// heard() on the thread that calls Admit.
class WriterGate {
 public:
  static constexpr int kMaxWriters = 8;
  void RequireProbes() noexcept { probed_ = true; }
  void Limit(int n) noexcept { limit_.store(n, std::memory_order_release); }
  // True: take the message of this writer (probe: it is a link probe).
  bool Admit(uint64_t writer, bool probe = false) noexcept {
    for (int i = 0; i < known_; ++i)
      if (writers_[i] == writer) return true;
    if (probed_ && !probe) return false;
    const int limit = limit_.load(std::memory_order_acquire);
    if (limit >= 0 && (probed_ || known_ >= limit)) return false;
    // Not limited (a launcher's or a monitor's reader), or to more writers than are remembered:
    // every writer is heard.
    if (known_ < kMaxWriters) writers_[known_++] = writer;
    return true;
  }
  // The distinct writers heard so far (up to kMaxWriters).
  int heard() const noexcept { return known_; }

 private:
  std::atomic<int> limit_{-1};  // -1: not limited yet
  bool probed_ = false;
  std::array<uint64_t, kMaxWriters> writers_{};
  int known_ = 0;
};

// The sample index of a link probe (Publisher::LinkCheck): subscribers drop such messages on
// arrival, before validation; they never reach a component and count as nothing but received.
inline constexpr uint64_t kProbeIndex = UINT64_MAX;

template <typename T>
class Publisher {
 public:
  Publisher() = default;
  // False when the backend refused the sample (never blocks longer than the QoS allows); each
  // refusal is counted.
  bool Write(const T& message) noexcept {
    if (!raw_) return false;
    if (raw_->Write(&message)) return true;
    failed_->fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  int matched_readers() const noexcept { return raw_ ? raw_->matched_readers() : 0; }
  // Every matched reader has acknowledged everything written so far.
  bool Acknowledged() const noexcept { return !raw_ || raw_->Acknowledged(); }
  // Samples the backend refused (a full writer history under RELIABLE KEEP_ALL, for one): in
  // lockstep each of them breaks the loop, so components report the count in their status.
  uint64_t failed_writes() const noexcept {
    return failed_ ? failed_->load(std::memory_order_relaxed) : 0;
  }
  // Proves the link to this publisher's readers before a run depends on it. A reliable DDS reader
  // that has only just matched a writer can lose that writer's first samples (across vendors,
  // DATA that arrives before the first HEARTBEAT is dropped, and the reader then starts after it),
  // a best-effort one any sample, and a KEEP_LAST 1 cache holds only the newest; yet a reader
  // admits only writers whose probe it heard (WriterGate::RequireProbes). The returned function,
  // called every few ms by the host until every component of the deployment is ready, writes a
  // probe message once `expected` readers have matched and another each time every matched reader
  // has acknowledged the ones before (at every call on a best-effort link, where that is at once);
  // it returns true from the first acknowledgement on: from then on each reader is in sync and
  // gets every sample written after, and it reports ready once it heard a probe. The function stays
  // valid while the writer lives, wherever the publisher is moved; it must not run once the
  // component may write samples.
  std::function<bool()> LinkCheck(int expected) const {
    RawWriter* raw = raw_.get();
    return [raw, expected, written = false, proven = false]() mutable {
      if (!raw) return true;
      if (raw->matched_readers() < expected) return false;
      const bool acknowledged = written && raw->Acknowledged();
      proven = proven || acknowledged;
      if (!written || acknowledged) {  // one probe in flight at a time
        T probe{};
        probe.k = kProbeIndex;
        written = raw->Write(&probe) || written;
      }
      return proven;
    };
  }
  explicit operator bool() const { return static_cast<bool>(raw_); }

 private:
  friend class Bus;
  explicit Publisher(std::unique_ptr<RawWriter> raw)
      : raw_(std::move(raw)), failed_(std::make_unique<std::atomic<uint64_t>>(0)) {}
  std::unique_ptr<RawWriter> raw_;
  std::unique_ptr<std::atomic<uint64_t>> failed_;  // read from the status thread
};

template <typename T>
class Subscriber {
 public:
  Subscriber() = default;

  // Takes the oldest valid sample not read before. Does not allocate for messages without strings.
  ReadStatus Take(T& out) noexcept;
  // As Take, waiting up to timeout for a new sample first.
  ReadStatus Wait(T& out, std::chrono::nanoseconds timeout) noexcept;

  // The counters so far. Take and Wait (the one reading thread) count; stats() may be called on any
  // other thread at the same time (a status thread): each counter is an atomic with one writer.
  SubscriberStats stats() const noexcept;
  // Writers this reader has matched. A writer may see a reader before the reader sees the writer,
  // and a VOLATILE reader gets nothing written before it matched: wait for both sides.
  int matched_writers() const noexcept { return raw_ ? raw_->events().matched_writers : 0; }
  // matched_writers() as a function that stays valid wherever the subscriber is moved.
  std::function<int()> MatchedWritersCount() const {
    RawReader* raw = raw_.get();
    return [raw] { return raw ? raw->events().matched_writers : 0; };
  }
  // Runs callback on the middleware's receive thread each time data arrives, typically to Take it
  // there and save a thread hop (DDS listeners beat waitsets by tens of microseconds a round trip).
  // The callback and other calls on this subscriber must not run concurrently. For the memory
  // backend it runs in the writer's thread, after the write.
  void SetDataCallback(std::function<void()> callback) {
    if (raw_) raw_->SetDataCallback(std::move(callback));
  }
  // Off: every valid sample is handed over in arrival order, none dropped for its index (the
  // caller places each by its index against a clock it owns: the stage's StageInput). A sample
  // index from the wire then cannot stop later samples from being read (one at 2^64 - 2 would
  // make every later one a "regression"). Before the first Take.
  void SetIndexOrdering(bool on) noexcept { ordered_ = on; }
  // Samples with an index at or beyond end are dropped and counted (window_dropped) before any
  // ordering: a run of N samples has none (ComponentContext sets N). Before the first Take.
  void SetIndexEnd(uint64_t end) noexcept { index_end_ = end; }
  // The gate on its writers (see WriterGate): the host limits it when the run starts.
  const std::shared_ptr<WriterGate>& gate() const noexcept { return gate_; }
  // Takes whatever has arrived before the run, for the host thread to call until it binds the
  // trigger (no Take or Wait meanwhile): link probes make their writers known to the gate, and
  // anything else is dropped and counted as foreign (no sample of a run is written before every
  // component has bound its trigger). Valid wherever the subscriber is moved.
  std::function<void()> PreRunDrain() {
    return [raw = raw_.get(), gate = gate_.get(), counts = counts_.get(), scratch = T{}]() mutable {
      uint64_t writer = 0;
      while (raw && raw->TakeNext(&scratch, &writer)) {
        Add(counts->received, 1);
        const bool probe = scratch.k == kProbeIndex;
        if (!gate->Admit(writer, probe) || !probe) Add(counts->foreign_dropped, 1);
      }
    };
  }
  explicit operator bool() const { return static_cast<bool>(raw_); }

 private:
  friend class Bus;
  explicit Subscriber(std::unique_ptr<RawReader> raw) : raw_(std::move(raw)) {}
  bool Accept(const T& m, uint64_t writer) noexcept;

  std::unique_ptr<RawReader> raw_;
  std::shared_ptr<WriterGate> gate_ = std::make_shared<WriterGate>();
  uint64_t writer_ = 0;
  T scratch_{};
  T last_{};
  bool has_last_ = false;
  bool ordered_ = true;
  uint64_t index_end_ = kProbeIndex;
  uint64_t next_k_ = 0;  // first index expected next (kPerSample, kBlock)
  // Written by the reading thread only (a plain load and store, no locked instruction), read by
  // stats() anywhere. In a unique_ptr so that the subscriber stays movable.
  struct Counters {
    std::atomic<uint64_t> received{0}, accepted{0}, invalid_dropped{0}, regressions_dropped{0},
        window_dropped{0}, foreign_dropped{0}, sequence_gaps{0}, stale_reads{0};
    std::atomic<const char*> last_invalid{nullptr};
  };
  static void Add(std::atomic<uint64_t>& counter, uint64_t n) noexcept {
    counter.store(counter.load(std::memory_order_relaxed) + n, std::memory_order_relaxed);
  }
  std::unique_ptr<Counters> counts_ = std::make_unique<Counters>();
};

class Bus {
 public:
  // Throws InvalidSpec naming the option when the backend is unknown or not built, the QoS file
  // is missing or malformed, or the domain id is outside 0..232.
  static std::unique_ptr<Bus> Create(const BusOptions& options);
  ~Bus();

  // Endpoints must not outlive their Bus.
  template <typename T>
  Publisher<T> CreatePublisher(const std::string& topic = MessageTraits<T>::kTopic) {
    return Publisher<T>(backend_->CreateWriter(Spec<T>(topic)));
  }
  template <typename T>
  Subscriber<T> CreateSubscriber(const std::string& topic = MessageTraits<T>::kTopic) {
    return Subscriber<T>(backend_->CreateReader(Spec<T>(topic)));
  }

  const BusOptions& options() const { return options_; }
  QosPolicy Qos(TopicClass c) const { return backend_->Qos(c); }
  // The QoS incompatibilities the middleware reported on this bus's readers and writers.
  std::vector<QosConflict> QosConflicts() const { return backend_->QosConflicts(); }

  // The backends this build has ("memory", "fastdds", "cyclonedds").
  static std::vector<std::string> Backends();
  // The Cyclone DDS domain configuration (XML) a bus with these options creates: for a tool of
  // Cyclone's own (ddsperf, through CYCLONEDDS_URI) to run as crest does. Empty without Cyclone.
  static std::string CycloneDdsConfig(const BusOptions& options);

 private:
  Bus(BusOptions options, std::unique_ptr<BusBackend> backend)
      : options_(std::move(options)), backend_(std::move(backend)) {}
  template <typename T>
  TopicSpec Spec(const std::string& topic) const {
    return {topic, MessageTraits<T>::kType, MessageTraits<T>::kClass,
            backend_->Qos(MessageTraits<T>::kClass)};
  }

  BusOptions options_;
  std::unique_ptr<BusBackend> backend_;
};

// ---------------------------------------------------------------------------------------------

template <typename T>
bool Subscriber<T>::Accept(const T& m, uint64_t writer) noexcept {
  if (!gate_->Admit(writer, m.k == kProbeIndex)) {
    Add(counts_->foreign_dropped, 1);
    return false;
  }
  if (m.k == kProbeIndex) return false;  // a link probe, not data
  if (const char* problem = Validate(m)) {
    Add(counts_->invalid_dropped, 1);
    counts_->last_invalid.store(problem, std::memory_order_relaxed);
    return false;
  }
  constexpr SequenceRule rule = MessageTraits<T>::kSequence;
  if (rule != SequenceRule::kNone && m.k >= index_end_) {
    Add(counts_->window_dropped, 1);
    return false;
  }
  if (!ordered_) return true;
  if constexpr (rule == SequenceRule::kNone) {
    return true;
  } else {
    if (has_last_ && m.k < next_k_) {
      Add(counts_->regressions_dropped, 1);
      return false;
    }
    if constexpr (rule != SequenceRule::kIncreasing) {
      if (has_last_ && m.k > next_k_) Add(counts_->sequence_gaps, m.k - next_k_);
    }
    if constexpr (rule == SequenceRule::kBlock) {
      next_k_ = m.k + m.count;
    } else {
      next_k_ = m.k + 1;
    }
    return true;
  }
}

template <typename T>
ReadStatus Subscriber<T>::Take(T& out) noexcept {
  if (!raw_) return ReadStatus::kNone;
  while (raw_->TakeNext(&scratch_, &writer_)) {
    Add(counts_->received, 1);
    if (!Accept(scratch_, writer_)) continue;
    Add(counts_->accepted, 1);
    last_ = scratch_;
    has_last_ = true;
    out = last_;
    return ReadStatus::kNew;
  }
  if (!has_last_) return ReadStatus::kNone;
  Add(counts_->stale_reads, 1);
  out = last_;
  return ReadStatus::kStale;
}

template <typename T>
ReadStatus Subscriber<T>::Wait(T& out, std::chrono::nanoseconds timeout) noexcept {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const uint64_t seen = raw_->arrivals();
    const uint64_t stale = counts_->stale_reads.load(std::memory_order_relaxed);
    const ReadStatus s = Take(out);
    if (s == ReadStatus::kNew) return s;
    // Undo the stale count of this internal poll: only the final answer counts.
    counts_->stale_reads.store(stale, std::memory_order_relaxed);
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline || !raw_->WaitForData(seen, deadline - now)) return Take(out);
  }
}

template <typename T>
SubscriberStats Subscriber<T>::stats() const noexcept {
  SubscriberStats s;
  if (!counts_) return s;  // moved from
  const Counters& c = *counts_;
  s.received = c.received.load(std::memory_order_relaxed);
  s.accepted = c.accepted.load(std::memory_order_relaxed);
  s.invalid_dropped = c.invalid_dropped.load(std::memory_order_relaxed);
  s.regressions_dropped = c.regressions_dropped.load(std::memory_order_relaxed);
  s.window_dropped = c.window_dropped.load(std::memory_order_relaxed);
  s.foreign_dropped = c.foreign_dropped.load(std::memory_order_relaxed);
  s.sequence_gaps = c.sequence_gaps.load(std::memory_order_relaxed);
  s.stale_reads = c.stale_reads.load(std::memory_order_relaxed);
  s.last_invalid = c.last_invalid.load(std::memory_order_relaxed);
  if (raw_) {
    const ReaderEvents e = raw_->events();
    s.deadline_missed = e.deadline_missed;
    s.liveliness_lost = e.liveliness_lost;
  }
  return s;
}

}  // namespace crest::transport
