#pragma once
// How many of the last N steps had an event (a deadline miss, a command at the drive limit): the
// windowed half of a watchdog, beside its in-a-row count, for events that come often but never many
// in a row (a flood's interleaved misses, a loop bouncing off its limit). Allocated once at
// construction; Record only indexes it (noexcept, allocation-free: the real-time path).
//
//   EventWindow w(8 * deadline_periods);
//   if (w.Record(tick, missed) >= 2 * deadline_periods) Trip();

#include <cstdint>
#include <vector>

namespace crest {

class EventWindow {
 public:
  explicit EventWindow(size_t steps) : slots_(steps == 0 ? 1 : steps, 0) {}

  // Records whether step n had the event (n increasing by one from any start) and returns how many
  // of the last size() steps had it, step n included.
  int Record(uint64_t n, bool event) noexcept {
    uint8_t& slot = slots_[n % slots_.size()];
    count_ += (event ? 1 : 0) - slot;
    slot = event ? 1 : 0;
    return count_;
  }
  int count() const noexcept { return count_; }
  size_t size() const noexcept { return slots_.size(); }

 private:
  std::vector<uint8_t> slots_;
  int count_ = 0;
};

}  // namespace crest
