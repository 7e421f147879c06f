#include "stage/stage_input.hpp"

#include <algorithm>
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
      drive_range_(drive_range),
      window_(static_cast<size_t>(kMissWindowFactor) *
              static_cast<size_t>(std::max(deadline_periods, 1))) {
  if (budget_ < 0 || static_cast<uint64_t>(budget_) + 1 >= kRing || deadline_periods_ < 1)
    throw InvalidSpec("stage input: latency budget " + std::to_string(budget_) +
                      " or deadline_periods " + std::to_string(deadline_periods_) +
                      " out of range");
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
