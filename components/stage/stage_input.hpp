#pragma once
// Logical execution time at the stage: which command drives each tick of the stage's sample clock,
// and the record of every tick (what crest simulate --replay reads). I/O-free, no DDS.

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "common/event_window.hpp"

namespace crest::components {

// What drives the stage at each tick under a latency budget of D samples (logical execution time):
// at tick s (the stage advancing s -> s + 1) the command computed from sample s - D, when it came
// in time; before tick D nothing was computed yet (0); a tick whose command has not come holds
// the value of the tick before (a DAC holds) and is a deadline miss; deadline_periods misses in a
// row trip the stage's own watchdog, and so do 2 x deadline_periods misses within any
// kMissWindowFactor x deadline_periods ticks (a quarter of the ticks held, not in a row: a flood or
// a starved host that the in-a-row count never sees; a stall trips the in-a-row count first, the
// window holding it and the odd miss before); from a trip (or the actuator's safe value, or
// a stop) on the stage gets its safe drive until the run ends. Whatever drives the stage decides
// with this one class: the plant emulator's rate loop, a DAC on the stage's sample clock (both
// through devices/stage_output.hpp) and crest simulate, which replays a realtime run's misses with
// it. Offer and Select are noexcept and allocation-free; one thread calls them, counters() any.
class StageInput {
 public:
  enum class Kind : uint8_t {
    kOnTime,       // the command for this tick
    kBeforeFirst,  // s < D: no command can exist yet
    kMiss,         // its command had not come: the previous value held
    kSafe,         // latched: a watchdog (the stage's or the actuator's) or a supervisor trip
    kStop,         // latched: the run is stopping
  };
  enum class Offered : uint8_t {
    kAccepted,
    kLate,        // its tick has passed (k < s - D): never applied
    kFuture,      // beyond the stage clock (k > s): no such sample was measured yet
    kOutOfRange,  // |command| beyond the stage's drive range (or not finite)
    kDuplicate,   // a command for this sample was accepted already (a second writer)
  };
  struct Choice {
    double value = 0.0;
    Kind kind = Kind::kBeforeFirst;
    int64_t command_k = -1;  // the sample the applied value was computed from (-1: none)
  };
  struct Counts {
    uint64_t misses = 0, late = 0, future = 0, out_of_range = 0, duplicates = 0;
  };

  // The window of the second watchdog, in multiples of deadline_periods.
  static constexpr int kMissWindowFactor = 8;

  StageInput(int budget_samples, int deadline_periods, double safe_drive, double drive_range);
  // A drive command for sample k, offered while the stage is at tick s (before Select(s)).
  Offered Offer(uint64_t k, double command, uint64_t s) noexcept;
  // The value for tick s; called once per tick, s increasing by one.
  Choice Select(uint64_t s) noexcept;
  // From the next Select on, the safe drive (kSafe or kStop), until the run ends.
  void Latch(Kind why) noexcept;
  bool latched() const noexcept { return latched_ != Kind::kOnTime; }
  Kind latched_kind() const noexcept { return latched_; }
  // The tick of the trip by the stage's own watchdog (deadline_periods misses in a row, or within
  // the window), or -1; which of the two it was.
  int64_t tripped_at() const noexcept { return tripped_at_.load(std::memory_order_relaxed); }
  bool tripped_by_window() const noexcept { return by_window_.load(std::memory_order_relaxed); }
  int window_ticks() const noexcept { return static_cast<int>(window_.size()); }
  Counts counts() const noexcept;

 private:
  static constexpr uint64_t kRing = 512;  // > kMaxLatencyBudgetSamples + 1 slots in use
  struct Slot {
    uint64_t k = UINT64_MAX;
    double command = 0.0;
  };
  static void Bump(std::atomic<uint64_t>& c) noexcept {
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  int budget_, deadline_periods_;
  double safe_drive_, drive_range_;
  std::array<Slot, kRing> ring_{};
  double held_ = 0.0;
  int64_t held_k_ = -1;
  int in_a_row_ = 0;
  EventWindow window_;  // the misses of the last kMissWindowFactor x deadline_periods ticks
  Kind latched_ = Kind::kOnTime;  // kOnTime: not latched
  std::atomic<int64_t> tripped_at_{-1};
  std::atomic<bool> by_window_{false};
  std::atomic<uint64_t> misses_{0}, late_{0}, future_{0}, out_of_range_{0}, duplicates_{0};
};

// Inline: both sit on the loop's critical path, drive to stage to plant, once a sample. Out of line
// they cost the in-process loop 5 % (bench_loop BM_SimulateLocal pinned to one core: 648x real time
// against 680x inline).
inline StageInput::Offered StageInput::Offer(uint64_t k, double command, uint64_t s) noexcept {
  const uint64_t d = static_cast<uint64_t>(budget_);
  // Written so that no index overflows: k may be anything a writer sent (2^64 - 2, say).
  if (k > s) return Bump(future_), Offered::kFuture;
  if (s - k > d) return Bump(late_), Offered::kLate;
  if (!(std::abs(command) <= drive_range_)) return Bump(out_of_range_), Offered::kOutOfRange;
  Slot& slot = ring_[k & (kRing - 1)];
  if (slot.k == k) return Bump(duplicates_), Offered::kDuplicate;
  slot.k = k;
  slot.command = command;
  return Offered::kAccepted;
}

inline StageInput::Choice StageInput::Select(uint64_t s) noexcept {
  const uint64_t d = static_cast<uint64_t>(budget_);
  Choice c;
  if (latched()) {
    c.value = safe_drive_, c.kind = latched_;
  } else if (s < d) {
    c.value = held_, c.kind = Kind::kBeforeFirst;
  } else if (const Slot& slot = ring_[(s - d) & (kRing - 1)]; slot.k == s - d) {
    held_ = slot.command, held_k_ = static_cast<int64_t>(s - d), in_a_row_ = 0;
    c.value = held_, c.kind = Kind::kOnTime, c.command_k = held_k_;
    window_.Record(s, false);
  } else {
    Bump(misses_);
    c.value = held_, c.kind = Kind::kMiss, c.command_k = held_k_;
    const int in_window = window_.Record(s, true);
    const bool in_a_row = ++in_a_row_ >= deadline_periods_;
    if (in_a_row || in_window >= 2 * deadline_periods_) {  // safe from this tick on
      by_window_.store(!in_a_row, std::memory_order_relaxed);
      tripped_at_.store(static_cast<int64_t>(s), std::memory_order_relaxed);
      Latch(Kind::kSafe);
      c.value = safe_drive_, c.kind = Kind::kSafe, c.command_k = -1;
    }
  }
  return c;
}

// The stage record (emulator_record.csv, dac_record.csv): one row per tick,
//   k        the tick (the stage advancing k -> k + 1)
//   late_us  how late the tick was served (informational: not replayed)
//   command  the value applied over the tick, %.17g
//   command_k  the sample it was computed from (-1: none, or the safe drive)
//   safe     1: latched by a watchdog or a trip, 2: the stop, 0: a controller command
//   miss     1: the command for this tick (k - D) had not come, the value before was held
inline constexpr const char* kStageRecordHeader = "k,late_us,command,command_k,safe,miss";
// The safe column of a tick of this kind.
int SafeColumn(StageInput::Kind kind) noexcept;
// The kind a row's safe, miss and command_k columns say; false when they are no such row.
bool KindOfRow(const char* safe, const char* miss, long long command_k,
               StageInput::Kind* kind) noexcept;

}  // namespace crest::components
