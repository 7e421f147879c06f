#include "transport/memory/memory_backend.hpp"

#include <algorithm>
#include <condition_variable>
#include <map>
#include <mutex>
#include <vector>

#include "common/errors.hpp"
#include "transport/bus.hpp"
#include "transport/wire_fields.hpp"

namespace crest::transport {
namespace {

class ChannelBase {
 public:
  virtual ~ChannelBase() = default;
  virtual messages::MessageType type() const = 0;
};

template <typename T>
class MemoryReader;

// One topic in one domain and partition: its readers and, for TRANSIENT_LOCAL, the last samples.
template <typename T>
class Channel : public ChannelBase {
 public:
  messages::MessageType type() const override { return MessageTraits<T>::kType; }

  std::mutex mutex;
  std::vector<MemoryReader<T>*> readers;
  std::vector<T> history;  // transient local: up to history_depth newest samples, oldest first
  size_t history_depth = 0;
  int writers = 0;
  int callbacks = 0;  // readers with a data callback
};

// A bounded ring buffer allocated once: Push never allocates for messages without strings.
template <typename T>
class MemoryReader : public RawReader {
 public:
  MemoryReader(std::shared_ptr<Channel<T>> channel, const QosPolicy& qos)
      : channel_(std::move(channel)), deadline_(qos.deadline) {
    const size_t capacity = qos.keep_all
                                ? static_cast<size_t>(qos.max_samples > 0 ? qos.max_samples : 10000)
                                : static_cast<size_t>(qos.depth);
    ring_.resize(capacity);
    std::lock_guard<std::mutex> lock(channel_->mutex);
    for (const T& m : channel_->history) PushLocked(m);
    channel_->readers.push_back(this);
  }
  ~MemoryReader() override {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    auto& r = channel_->readers;
    r.erase(std::remove(r.begin(), r.end(), this), r.end());
  }

  // Called by writers with the channel mutex held.
  void PushLocked(const T& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    deadline_.Arrived(DeadlineWatch::Clock::now());
    ring_[(head_ + size_) % ring_.size()] = m;
    ++arrivals_;
    if (size_ < ring_.size()) {
      ++size_;
    } else {
      head_ = (head_ + 1) % ring_.size();  // KEEP_LAST: the oldest makes room
    }
    cv_.notify_one();
  }

  void SetDataCallback(std::function<void()> callback) override {
    std::lock_guard<std::mutex> channel_lock(channel_->mutex);
    std::lock_guard<std::mutex> lock(callback_mutex_);
    channel_->callbacks += (callback ? 1 : 0) - (callback_ ? 1 : 0);
    callback_ = std::move(callback);
  }
  // Runs the data callback outside the channel and queue locks (the callback may write to other
  // channels), under its own lock so that removing it waits for a running one.
  void NotifyCallback() {
    std::lock_guard<std::mutex> lock(callback_mutex_);
    if (callback_) callback_();
  }

  bool TakeNext(void* message, uint64_t* writer) noexcept override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (size_ == 0) return false;
    *writer = 1;  // in this process
    *static_cast<T*>(message) = ring_[head_];
    head_ = (head_ + 1) % ring_.size();
    --size_;
    return true;
  }

  uint64_t arrivals() const noexcept override {
    std::lock_guard<std::mutex> lock(mutex_);
    return arrivals_;
  }
  bool WaitForData(uint64_t seen, std::chrono::nanoseconds timeout) noexcept override {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return arrivals_ != seen; });
  }

  ReaderEvents events() const noexcept override {
    std::lock_guard<std::mutex> lock(mutex_);
    ReaderEvents e;
    e.deadline_missed = deadline_.Missed(DeadlineWatch::Clock::now());
    e.matched_writers = channel_->writers;
    return e;
  }

 private:
  std::shared_ptr<Channel<T>> channel_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<T> ring_;
  size_t head_ = 0, size_ = 0;
  uint64_t arrivals_ = 0;
  DeadlineWatch deadline_;
  std::mutex callback_mutex_;  // held while the callback runs
  std::function<void()> callback_;
};

template <typename T>
class MemoryWriter : public RawWriter {
 public:
  explicit MemoryWriter(std::shared_ptr<Channel<T>> channel) : channel_(std::move(channel)) {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    ++channel_->writers;
  }
  ~MemoryWriter() override {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    // As in DDS, transient local history lives with its writers.
    if (--channel_->writers == 0) channel_->history.clear();
  }
  bool Write(const void* message) noexcept override {
    const T& m = *static_cast<const T*>(message);
    bool any_callback = false;
    {
      std::lock_guard<std::mutex> lock(channel_->mutex);
      for (MemoryReader<T>* r : channel_->readers) r->PushLocked(m);
      if (channel_->history_depth > 0) {
        if (channel_->history.size() == channel_->history_depth)
          channel_->history.erase(channel_->history.begin());
        channel_->history.push_back(m);
      }
      any_callback = channel_->callbacks > 0;
    }
    if (any_callback) {
      // Readers are notified outside the channel lock. Readers are created and destroyed during
      // set-up, not while data flows, so the list is stable here.
      for (MemoryReader<T>* r : channel_->readers) r->NotifyCallback();
    }
    return true;
  }
  int matched_readers() const noexcept override {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    return static_cast<int>(channel_->readers.size());
  }
  bool Acknowledged() const noexcept override { return true; }  // delivered inside Write

 private:
  std::shared_ptr<Channel<T>> channel_;
};

// Process-wide: every memory Bus in the process shares the channels of its domain and partition.
struct Registry {
  std::mutex mutex;
  std::map<std::tuple<int, std::string, std::string>, std::shared_ptr<ChannelBase>> channels;
};
Registry& GetRegistry() {
  static Registry r;
  return r;
}

class MemoryBackend : public BusBackend {
 public:
  MemoryBackend(int domain, std::string partition, QosTable qos)
      : domain_(domain), partition_(std::move(partition)), qos_(std::move(qos)) {}

  std::unique_ptr<RawWriter> CreateWriter(const TopicSpec& spec) override {
    switch (spec.type) {
#define CREST_MEMORY_WRITER(Name)      \
  case messages::MessageType::k##Name: \
    return std::make_unique<MemoryWriter<messages::Name>>(Get<messages::Name>(spec));
      CREST_WIRE_MESSAGES(CREST_MEMORY_WRITER)
#undef CREST_MEMORY_WRITER
    }
    return nullptr;
  }

  std::unique_ptr<RawReader> CreateReader(const TopicSpec& spec) override {
    switch (spec.type) {
#define CREST_MEMORY_READER(Name)      \
  case messages::MessageType::k##Name: \
    return std::make_unique<MemoryReader<messages::Name>>(Get<messages::Name>(spec), spec.qos);
      CREST_WIRE_MESSAGES(CREST_MEMORY_READER)
#undef CREST_MEMORY_READER
    }
    return nullptr;
  }

  QosPolicy Qos(TopicClass c) const override { return qos_.at(c); }

 private:
  template <typename T>
  std::shared_ptr<Channel<T>> Get(const TopicSpec& spec) {
    Registry& r = GetRegistry();
    std::lock_guard<std::mutex> lock(r.mutex);
    auto& slot = r.channels[{domain_, partition_, spec.topic}];
    if (!slot) {
      auto channel = std::make_shared<Channel<T>>();
      channel->history_depth = spec.qos.transient_local ? static_cast<size_t>(spec.qos.depth) : 0;
      channel->history.reserve(channel->history_depth);
      slot = channel;
    }
    if (slot->type() != MessageTraits<T>::kType) {
      throw InvalidSpec("topic " + spec.topic + " already carries another message type than " +
                        MessageTraits<T>::kTypeName);
    }
    return std::static_pointer_cast<Channel<T>>(slot);
  }

  int domain_;
  std::string partition_;
  QosTable qos_;
};

}  // namespace

std::unique_ptr<BusBackend> CreateMemoryBackend(const BusOptions& options, QosTable qos) {
  return std::make_unique<MemoryBackend>(options.domain_id, options.partition, std::move(qos));
}

}  // namespace crest::transport
