#pragma once
// What a transport backend implements. Components never see this: they use bus.hpp.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "transport/qos.hpp"

namespace crest::transport {

struct TopicSpec {
  std::string topic;
  messages::MessageType type;
  TopicClass topic_class;
  QosPolicy qos;
};

// Events a reader observes besides data.
struct ReaderEvents {
  uint64_t deadline_missed = 0;  // requested deadline missed, total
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

class BusBackend {
 public:
  virtual ~BusBackend() = default;
  virtual std::unique_ptr<RawWriter> CreateWriter(const TopicSpec& spec) = 0;
  virtual std::unique_ptr<RawReader> CreateReader(const TopicSpec& spec) = 0;
  // The QoS a topic class gets in the current mode, as this backend's QoS file defines it.
  virtual QosPolicy Qos(TopicClass c) const = 0;
};

}  // namespace crest::transport
