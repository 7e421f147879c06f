#include "plant_emulator/emulator_core.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "common/rounding.hpp"

namespace crest::components {

using crone::kTwoPi;

crone::Zpk EmulatedPlant(const EmulatorParams& p) {
  crone::Zpk plant = p.plant;
  if (p.mass_scale != 1.0) {
    // gain / (s^2 + c s + k) (monic: the model's mass is 1 in these units) -> gain / (m s^2 + c s +
    // k) = (gain / m) / (s^2 + (c / m) s + k / m), m = mass_scale. The loader checked the form.
    const crone::Complex p1 = plant.poles()[0], p2 = plant.poles()[1];
    const double m = p.mass_scale, half_c = -(p1 + p2).real() / (2.0 * m), k = (p1 * p2).real() / m;
    const double disc = half_c * half_c - k;
    const std::vector<crone::Complex> poles =
        disc >= 0.0
            ? std::vector<crone::Complex>{-half_c + std::sqrt(disc), -half_c - std::sqrt(disc)}
            : std::vector<crone::Complex>{{-half_c, std::sqrt(-disc)},
                                          {-half_c, -std::sqrt(-disc)}};
    plant = crone::Zpk(plant.gain() / m, {}, poles, plant.delay_s());
  }
  if (p.gain_scale != 1.0)
    plant = crone::Zpk(plant.gain() * p.gain_scale, plant.zeros(), plant.poles(), plant.delay_s());
  for (const Resonance& r : p.resonances) {
    const double w = crone::HzToRadS(r.frequency_hz), z = r.damping;
    const double wd = w * std::sqrt(std::max(0.0, 1.0 - z * z));
    // w^2 / (s^2 + 2 z w s + w^2): unit DC gain.
    plant =
        plant * crone::Zpk(w * w, {}, {crone::Complex(-z * w, wd), crone::Complex(-z * w, -wd)});
  }
  return plant;
}

EmulatorCore::EmulatorCore(const EmulatorParams& params, double sample_rate_hz, int input_lead)
    : params_(params),
      sample_time_s_(1.0 / sample_rate_hz),
      plant_(EmulatedPlant(params), 1.0 / sample_rate_hz, input_lead),
      rng_(params.seed),
      normal_(0.0, 1.0),
      counts_per_m_(1.0 / params.encoder_resolution_m) {
  if (params_.sensor_noise_m > 0.0) noise_ = params_.sensor_noise_m * normal_(rng_);
}

double EmulatorCore::Position() const noexcept {
  return plant_.Output() + params_.initial_position_m;
}

int64_t EmulatorCore::Counts() const noexcept {
  return FloorToInt64((Position() + noise_) * counts_per_m_);
}

void EmulatorCore::PushInput(double u) noexcept {
  const Disturbance& d = params_.disturbance;
  const double j = static_cast<double>(plant_.inputs());
  double force = u + d.bias;
  if (d.amplitude != 0.0)
    force += d.amplitude * std::sin(kTwoPi * d.frequency_hz * sample_time_s_ * j);
  plant_.PushInput(force);
}

void EmulatorCore::Advance() noexcept {
  plant_.Advance();
  ++k_;
  if (params_.sensor_noise_m > 0.0) noise_ = params_.sensor_noise_m * normal_(rng_);
}

}  // namespace crest::components
