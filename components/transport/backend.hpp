#pragma once
// What a transport backend implements. Components never see this: they use bus.hpp.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "transport/qos.hpp"

namespace crest::transport {

struct TopicSpec {
  std::string topic;
  messages::MessageType type;
  TopicClass topic_class;
  QosPolicy qos;
};

// A reader's deadline watchdog, kept by crest instead of the middleware: one miss for each full
// deadline period that passes without a sample, counted from the last arrival (DDS's
// requested-deadline-missed total), read at arrivals and whenever the count is asked for. No timer:
// DDS's own deadline QoS re-arms a timer on the middleware's event thread at every write and every
// arrival, and Fast DDS 2.9 wakes that thread for each (one hop cost 24-38 us with it, 16 us
// without, raw UDP 14.4 us; `crest bench transport --backends udp,fastdds`). So no crest entity
// carries a DDS deadline. Not thread-safe: the reader's own mutex guards it.
class DeadlineWatch {
 public:
  using Clock = std::chrono::steady_clock;
  explicit DeadlineWatch(std::optional<std::chrono::nanoseconds> period) : period_(period) {}
  void Arrived(Clock::time_point now) noexcept {
    missed_ += Periods(now);
    last_ = now;
    seen_ = true;
  }
  uint64_t Missed(Clock::time_point now) const noexcept { return missed_ + Periods(now); }

 private:
  // Full periods since the last arrival: a gap of exactly one period is not yet a miss.
  uint64_t Periods(Clock::time_point now) const noexcept {
    if (!period_ || !seen_ || now <= last_ || period_->count() <= 0) return 0;
    return static_cast<uint64_t>((now - last_ - std::chrono::nanoseconds(1)) / *period_);
  }

  std::optional<std::chrono::nanoseconds> period_;
  Clock::time_point last_{};
  bool seen_ = false;
  uint64_t missed_ = 0;
};

// Events a reader observes besides data.
struct ReaderEvents {
  uint64_t deadline_missed = 0;  // deadline periods without a sample, total (DeadlineWatch)
  uint64_t liveliness_lost = 0;  // a matched writer became not alive, total
  int matched_writers = 0;
};

class RawWriter {
 public:
  virtual ~RawWriter() = default;
  // message points to the plain struct of the writer's type.
  virtual bool Write(const void* message) noexcept = 0;
  virtual int matched_readers() const noexcept = 0;
  // Every matched reader has acknowledged everything written so far (always true when
  // delivery is synchronous, as in the memory backend).
  virtual bool Acknowledged() const noexcept = 0;
};

class RawReader {
 public:
  virtual ~RawReader() = default;
  // Takes the oldest waiting sample into *message (the plain struct of the reader's type) and the
  // identity of the writer that sent it into *writer (the same number for every sample of one
  // writer while it lives; the memory backend's in-process writers are all 1). Returns false when
  // none is waiting.
  virtual bool TakeNext(void* message, uint64_t* writer) noexcept = 0;
  // How many samples have arrived so far. Read it before draining with TakeNext; then
  // WaitForData(seen, ..) returns as soon as anything arrived after that read, so a sample landing
  // between the drain and the wait is never slept through.
  virtual uint64_t arrivals() const noexcept = 0;
  // Blocks until arrivals() != seen or the timeout passes; returns false on timeout.
  virtual bool WaitForData(uint64_t seen, std::chrono::nanoseconds timeout) noexcept = 0;
  virtual ReaderEvents events() const noexcept = 0;
  // Called, on the middleware's own thread, whenever data arrives (after it can be taken). Set it
  // before data flows; an empty function removes it.
  virtual void SetDataCallback(std::function<void()> callback) = 0;
};

// An incompatibility the middleware reported: a reader whose requested QoS a writer of its topic
// does not offer, or a writer that offers less than a reader requests. DDS never matches such a
// pair, so nothing flows between them and, without this, nothing says why (issue 37, item 2: a
// far host with another durability just hung until the timeout).
struct QosConflict {
  std::string topic;
  bool reader = true;  // this participant's reader (requested), else its writer (offered)
  std::string policy;  // the last policy found incompatible: "DURABILITY", "RELIABILITY", ...
  uint64_t count = 0;  // incompatible matches so far
  std::string Describe() const;  // "component_status: a reader here requests DURABILITY ..."
};

// The standard QoS policy ids (DDS 1.4, 2.2.3; both vendors number them so): "DURABILITY" for 2.
std::string QosPolicyName(uint32_t id);
inline constexpr uint32_t kPartitionPolicyId = 10;

// What a backend's participant was told of its endpoints' conflicts, from the middleware's
// threads; read by the process host. A PARTITION mismatch is not one (another run on the domain).
class QosConflictLog {
 public:
  // The topic of an endpoint, by the handle the middleware calls back with.
  void Remember(uint64_t endpoint, const std::string& topic);
  void Add(uint64_t endpoint, bool reader, uint32_t policy_id, uint64_t total);
  std::vector<QosConflict> Conflicts() const;

 private:
  mutable std::mutex mutex_;
  std::map<uint64_t, std::string> topics_;
  std::map<std::pair<uint64_t, bool>, QosConflict> conflicts_;  // by endpoint and side
};

class BusBackend {
 public:
  virtual ~BusBackend() = default;
  // The QoS incompatibilities reported so far (none on a backend that cannot have them).
  virtual std::vector<QosConflict> QosConflicts() const { return {}; }
  virtual std::unique_ptr<RawWriter> CreateWriter(const TopicSpec& spec) = 0;
  virtual std::unique_ptr<RawReader> CreateReader(const TopicSpec& spec) = 0;
  // The QoS a topic class gets in the current mode, as this backend's QoS file defines it.
  virtual QosPolicy Qos(TopicClass c) const = 0;
};

}  // namespace crest::transport
