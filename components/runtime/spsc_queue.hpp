#pragma once
// A single-producer single-consumer ring of fixed capacity, allocated once: the real-time step
// pushes, a housekeeping thread pops (telemetry published off the real-time thread).

#include <atomic>
#include <cstddef>
#include <memory>

namespace crest::runtime {

template <typename T>
class SpscQueue {
 public:
  explicit SpscQueue(size_t capacity)
      : slots_(std::make_unique<T[]>(capacity + 1)), size_(capacity + 1) {}

  // False when full (nothing written).
  bool Push(const T& v) noexcept {
    const size_t t = tail_.load(std::memory_order_relaxed);
    const size_t next = (t + 1) % size_;
    if (next == head_.load(std::memory_order_acquire)) return false;
    slots_[t] = v;
    tail_.store(next, std::memory_order_release);
    return true;
  }
  // False when empty.
  bool Pop(T& v) noexcept {
    const size_t h = head_.load(std::memory_order_relaxed);
    if (h == tail_.load(std::memory_order_acquire)) return false;
    v = slots_[h];
    head_.store((h + 1) % size_, std::memory_order_release);
    return true;
  }
  bool Empty() const noexcept {
    return head_.load(std::memory_order_acquire) == tail_.load(std::memory_order_acquire);
  }

 private:
  std::unique_ptr<T[]> slots_;
  size_t size_;
  std::atomic<size_t> head_{0}, tail_{0};
};

}  // namespace crest::runtime
