#include "stage/stage_input.hpp"

#include <cmath>
#include <cstring>
#include <string>

#include "common/errors.hpp"

namespace crest::components {

StageInput::StageInput(int budget_samples, int deadline_periods, double safe_drive,
                       double drive_range)
    : budget_(budget_samples),
      deadline_periods_(deadline_periods),
      safe_drive_(safe_drive),
      drive_range_(drive_range) {
  if (budget_ < 0 || static_cast<uint64_t>(budget_) + 1 >= kRing || deadline_periods_ < 1)
    throw InvalidSpec("stage input: latency budget " + std::to_string(budget_) +
                      " or deadline_periods " + std::to_string(deadline_periods_) +
                      " out of range");
}

StageInput::Offered StageInput::Offer(uint64_t k, double command, uint64_t s) noexcept {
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

StageInput::Choice StageInput::Select(uint64_t s) noexcept {
  const uint64_t d = static_cast<uint64_t>(budget_);
  Choice c;
  if (latched()) {
    c.value = safe_drive_, c.kind = latched_;
  } else if (s < d) {
    c.value = held_, c.kind = Kind::kBeforeFirst;
  } else if (const Slot& slot = ring_[(s - d) & (kRing - 1)]; slot.k == s - d) {
    held_ = slot.command, held_k_ = static_cast<int64_t>(s - d), in_a_row_ = 0;
    c.value = held_, c.kind = Kind::kOnTime, c.command_k = held_k_;
  } else {
    Bump(misses_);
    c.value = held_, c.kind = Kind::kMiss, c.command_k = held_k_;
    if (++in_a_row_ >= deadline_periods_) {  // the stage's own watchdog: safe from this tick on
      tripped_at_.store(static_cast<int64_t>(s), std::memory_order_relaxed);
      Latch(Kind::kSafe);
      c.value = safe_drive_, c.kind = Kind::kSafe, c.command_k = -1;
    }
  }
  return c;
}

void StageInput::Latch(Kind why) noexcept {
  if (!latched()) latched_ = why;  // the first cause stays
}

StageInput::Counts StageInput::counts() const noexcept {
  return {misses_.load(std::memory_order_relaxed), late_.load(std::memory_order_relaxed),
          future_.load(std::memory_order_relaxed), out_of_range_.load(std::memory_order_relaxed),
          duplicates_.load(std::memory_order_relaxed)};
}

int SafeColumn(StageInput::Kind kind) noexcept {
  return kind == StageInput::Kind::kStop ? 2 : kind == StageInput::Kind::kSafe ? 1 : 0;
}

bool KindOfRow(const char* safe, const char* miss, long long command_k,
               StageInput::Kind* kind) noexcept {
  using Kind = StageInput::Kind;
  const bool miss_set = std::strcmp(miss, "1") == 0;
  if (!miss_set && std::strcmp(miss, "0") != 0) return false;
  if (std::strcmp(safe, "2") == 0) {
    *kind = Kind::kStop;
  } else if (std::strcmp(safe, "1") == 0) {
    *kind = Kind::kSafe;
  } else if (std::strcmp(safe, "0") != 0) {
    return false;
  } else {
    *kind = miss_set ? Kind::kMiss : command_k < 0 ? Kind::kBeforeFirst : Kind::kOnTime;
  }
  return true;
}

}  // namespace crest::components
