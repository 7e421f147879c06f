#include "actuator_output/actuator_core.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "common/rounding.hpp"

namespace crest::components {

ActuatorCore::ActuatorCore(const ActuatorParams& params, double sample_rate_hz)
    : params_(params),
      max_step_(params.slew_per_s / sample_rate_hz),
      q_(params.dac_bits == 0 ? 0.0 : 2.0 * params.dac_range / std::ldexp(1.0, params.dac_bits)),
      per_q_(q_ == 0.0 ? 0.0 : 1.0 / q_),
      last_(params.safe_value) {}

double ActuatorCore::Quantise(double v) const noexcept {
  double q = q_ == 0.0 ? v : RoundHalfAway(v * per_q_) * q_;
  // A limit that is not a whole number of DAC steps: the nearest step may lie beyond it, and the
  // stage would refuse it as beyond its range (the DAC holds, its watchdog trips). The step below.
  if (std::abs(q) > params_.limit && std::abs(v) <= params_.limit) q -= std::copysign(q_, q);
  return std::clamp(q, -params_.dac_range, params_.dac_range);
}

double ActuatorCore::Command(double u, messages::Flags<messages::DriveFlag>* flags) noexcept {
  messages::Flags<messages::DriveFlag> f = messages::DriveFlag::kValid;
  double v = u;
  if (v > params_.limit || v < -params_.limit) {
    v = std::clamp(v, -params_.limit, params_.limit);
    f |= messages::DriveFlag::kSaturated;
  }
  if (std::abs(v - last_) > max_step_) {
    v = last_ + std::copysign(max_step_, v - last_);
    f |= messages::DriveFlag::kSlewLimited;
  }
  last_ = v;
  if (flags) *flags = f;
  return Quantise(v);
}

double ActuatorCore::Safe() noexcept {
  last_ = params_.safe_value;
  return Quantise(params_.safe_value);
}

}  // namespace crest::components
