#pragma once
// The rate loop of a realtime process and the step statistics the host keeps per component.

#include <spdlog/spdlog.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <thread>
#include <vector>

#include "runtime/component.hpp"
#include "runtime/latency_histogram.hpp"

namespace crest::runtime {

// Step time and sample counts of one component, written on the stepping thread.
struct StepStats {
  std::atomic<int64_t> last_ns{0}, max_ns{0};
  // Ticks served more than one period late (tick stats only).
  std::atomic<uint64_t> missed_periods{0};
  std::atomic<bool> failed{false};  // a Step returned StepStatus::kFailed
  LatencyHistogram histogram;       // one writer: the thread that steps (or ticks) the component
  void Record(int64_t ns) noexcept {
    histogram.Add(ns);
    last_ns.store(ns, std::memory_order_relaxed);
    if (ns > max_ns.load(std::memory_order_relaxed)) max_ns.store(ns, std::memory_order_relaxed);
  }
};

// CLOCK_MONOTONIC in ns.
int64_t MonotonicNs() noexcept;

// The rate loop of a realtime process: one thread that sleeps to absolute deadlines start + k T
// (clock_nanosleep on CLOCK_MONOTONIC, so lateness never accumulates) and ticks the components that
// act on the wall clock. A period served more than one period late is a missed deadline; periods
// are never skipped (a late wake-up ticks every period due, oldest first).
class RateLoop {
 public:
  struct Ticked {
    Component* component;
    StepStats* stats;
    uint64_t every = 1;  // ticked every this many periods of the loop
  };
  RateLoop(std::vector<Ticked> ticked, double rate_hz, ThreadScheduling scheduling, double spin_us,
           spdlog::logger& log)
      : ticked_(std::move(ticked)),
        rate_hz_(rate_hz),
        scheduling_(std::move(scheduling)),
        spin_ns_(std::llround(spin_us * 1e3)),
        log_(log) {
    thread_ = std::thread([this] { Run(); });
  }
  ~RateLoop() { Stop(); }
  void Stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  // After Stop.
  const LatencyHistogram& lateness() const { return lateness_; }
  uint64_t missed() const { return missed_; }
  double rate_hz() const { return rate_hz_; }

 private:
  void Run();

  std::vector<Ticked> ticked_;
  double rate_hz_;
  ThreadScheduling scheduling_;
  int64_t spin_ns_;
  spdlog::logger& log_;
  std::atomic<bool> stop_{false};
  LatencyHistogram lateness_;
  uint64_t missed_ = 0;
  std::thread thread_;
};

}  // namespace crest::runtime
