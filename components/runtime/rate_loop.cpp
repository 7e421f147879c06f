#include "runtime/rate_loop.hpp"

#include <pthread.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

#include "runtime/priority.hpp"

namespace crest::runtime {

int64_t MonotonicNs() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

void RateLoop::Run() {
  pthread_setname_np(pthread_self(), "rate loop");  // as crest launch reports where CPU goes
  // The middleware's threads, where components step on their inputs, run one below (the host
  // raised them when it created the buses).
  if (const std::string refused = ApplyScheduling(scheduling_); !refused.empty()) {
    log_.warn("rate loop: {}: running at normal priority on any CPU it is allowed", refused);
  } else if (scheduling_.priority > 0 || !scheduling_.cpus.empty()) {
    log_.info("rate loop: {}", Describe(scheduling_));
  }
  const int64_t start = MonotonicNs();
  const double period_ns = 1e9 / rate_hz_;
  const int64_t one_period = std::llround(period_ns);
  uint64_t period = 1;
  auto deadline_of = [&](uint64_t k) {
    return start + std::llround(static_cast<double>(k) * period_ns);
  };
  while (!stop_.load(std::memory_order_relaxed)) {
    const int64_t deadline = deadline_of(period);
    const int64_t wake = deadline - spin_ns_;
    timespec ts{static_cast<time_t>(wake / 1000000000), static_cast<long>(wake % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    while (spin_ns_ > 0 && MonotonicNs() < deadline) {
    }
    const int64_t now = MonotonicNs();
    for (; deadline_of(period) <= now && !stop_.load(std::memory_order_relaxed); ++period) {
      const int64_t late = now - deadline_of(period);
      lateness_.Add(late);
      const bool missed = late > one_period;
      missed_ += missed ? 1 : 0;
      for (const Ticked& t : ticked_) {
        if (period % t.every != 0) continue;
        const int64_t t0 = MonotonicNs();
        const StepStatus status = t.component->Tick(period, late);
        t.stats->Record(MonotonicNs() - t0);
        if (status == StepStatus::kFailed) t.stats->failed.store(true, std::memory_order_release);
        if (missed) t.stats->missed_periods.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }
}

}  // namespace crest::runtime
