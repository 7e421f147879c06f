#pragma once
// The actuator output's I/O-free core: limits, slew rate, DAC quantisation, the safe value.

#include <cstdint>

#include "actuator_output/actuator_params.hpp"
#include "common/event_window.hpp"
#include "transport/messages.hpp"

namespace crest::components {

// Limits, slew rate and DAC quantisation; the safe value when commands stop.
class ActuatorCore {
 public:
  ActuatorCore(const ActuatorParams& params, double sample_rate_hz);
  // The drive command for u_k; *flags gets kValid, and kSaturated and kSlewLimited as they apply.
  double Command(double u, messages::Flags<messages::DriveFlag>* flags) noexcept;
  // The output when the watchdog has gone off (slew-limited towards the safe value is not used:
  // a stage under a lost controller is driven to the safe value at once).
  double Safe() noexcept;
  const ActuatorParams& params() const { return params_; }

 private:
  double Quantise(double v) const noexcept;
  ActuatorParams params_;
  double max_step_;
  double q_ = 0.0, per_q_ = 0.0;  // DAC step and its inverse (0: no quantisation)
  double last_ = 0.0;
};

// The supervisor's bound on time at the drive limit: n = saturation_trip_periods commands in a
// row at the limit, or n within any kSaturationWindowFactor x n commands, trip it (0: never).
// Allocation-free after construction; one thread calls Record.
class SaturationSupervisor {
 public:
  explicit SaturationSupervisor(int trip_periods)
      : n_(trip_periods),
        window_(static_cast<size_t>(kSaturationWindowFactor) *
                static_cast<size_t>(trip_periods > 0 ? trip_periods : 1)) {}
  // Command k (k increasing by one) was saturated or not; true when this one trips the supervisor.
  bool Record(uint64_t k, bool saturated) noexcept {
    const int in_window = window_.Record(k, saturated);
    in_a_row_ = saturated ? in_a_row_ + 1 : 0;
    if (n_ <= 0 || !saturated) return false;
    by_window_ = in_a_row_ < n_;
    return in_a_row_ >= n_ || in_window >= n_;
  }
  // Whether the trip was the window's (not n in a row).
  bool by_window() const noexcept { return by_window_; }
  size_t window() const noexcept { return window_.size(); }

 private:
  int n_;
  EventWindow window_;
  int in_a_row_ = 0;
  bool by_window_ = false;
};

}  // namespace crest::components
