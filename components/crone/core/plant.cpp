#include "crone/core/plant.hpp"

#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {

Plant Plant::FromModel(Zpk model) {
  Plant plant;
  plant.delay_s_ = model.delay_s();
  plant.model_ = std::move(model);
  return plant;
}

Plant Plant::FromData(FrequencyData measured, double delay_s) {
  if (!std::isfinite(delay_s) || delay_s < 0.0) {
    std::ostringstream msg;
    msg << "plant delay_s = " << delay_s << " must be finite and >= 0";
    throw InvalidSpec(msg.str());
  }
  Plant plant;
  plant.data_ = std::move(measured);
  plant.delay_s_ = delay_s;
  return plant;
}

double Plant::Magnitude(double omega_rad_s) const {
  return model_ ? model_->Magnitude(omega_rad_s) : data_->Magnitude(omega_rad_s);
}

double Plant::PhaseRad(double omega_rad_s, bool with_delay) const {
  const double phase = model_ ? model_->PhaseRad(omega_rad_s) : data_->PhaseRad(omega_rad_s);
  return with_delay ? phase : phase + omega_rad_s * delay_s_;
}

Complex Plant::Evaluate(double omega_rad_s, bool with_delay) const {
  return std::polar(Magnitude(omega_rad_s), PhaseRad(omega_rad_s, with_delay));
}

}  // namespace crest::crone
