#pragma once
// The actuator output's I/O-free core: limits, slew rate, DAC quantisation, the safe value.

#include "actuator_output/actuator_params.hpp"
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

}  // namespace crest::components
