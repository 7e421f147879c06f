#include "crone/core/frequency_data.hpp"

#include <algorithm>
#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {

FrequencyData::FrequencyData(std::vector<double> omega_rad_s, std::vector<Complex> values)
    : omega_(std::move(omega_rad_s)), values_(std::move(values)) {
  if (omega_.size() != values_.size() || omega_.size() < 2) {
    throw InvalidSpec("frequency data needs at least two points and one value per frequency");
  }
  for (size_t i = 0; i < omega_.size(); ++i) {
    const bool ordered = i == 0 || omega_[i] > omega_[i - 1];
    if (!std::isfinite(omega_[i]) || omega_[i] <= 0.0 || !ordered) {
      std::ostringstream msg;
      msg << "frequency data point " << i << ": frequency " << omega_[i]
          << " rad/s must be positive, finite and increasing";
      throw InvalidSpec(msg.str());
    }
    if (!std::isfinite(values_[i].real()) || !std::isfinite(values_[i].imag()) ||
        values_[i] == Complex(0.0, 0.0)) {
      std::ostringstream msg;
      msg << "frequency data point " << i << ": value " << values_[i]
          << " must be finite and non-zero";
      throw InvalidSpec(msg.str());
    }
  }
  log_magnitude_.reserve(values_.size());
  phase_.reserve(values_.size());
  for (size_t i = 0; i < values_.size(); ++i) {
    log_magnitude_.push_back(std::log(std::abs(values_[i])));
    const double raw = std::arg(values_[i]);
    phase_.push_back(i == 0 ? raw : phase_.back() + WrapPi(raw - phase_.back()));
  }
}

std::pair<size_t, double> FrequencyData::Locate(double omega_rad_s) const {
  if (!(omega_rad_s >= omega_.front() && omega_rad_s <= omega_.back())) {
    std::ostringstream msg;
    msg << "frequency " << omega_rad_s << " rad/s is outside the measured range [" << omega_.front()
        << ", " << omega_.back() << "] rad/s";
    throw InvalidSpec(msg.str());
  }
  auto upper = std::upper_bound(omega_.begin(), omega_.end(), omega_rad_s);
  size_t i =
      upper == omega_.end() ? omega_.size() - 2 : static_cast<size_t>(upper - omega_.begin()) - 1;
  const double t = std::log(omega_rad_s / omega_[i]) / std::log(omega_[i + 1] / omega_[i]);
  return {i, t};
}

double FrequencyData::Magnitude(double omega_rad_s) const {
  auto [i, t] = Locate(omega_rad_s);
  return std::exp(log_magnitude_[i] + t * (log_magnitude_[i + 1] - log_magnitude_[i]));
}

double FrequencyData::PhaseRad(double omega_rad_s) const {
  auto [i, t] = Locate(omega_rad_s);
  return phase_[i] + t * (phase_[i + 1] - phase_[i]);
}

Complex FrequencyData::Evaluate(double omega_rad_s) const {
  return std::polar(Magnitude(omega_rad_s), PhaseRad(omega_rad_s));
}

}  // namespace crest::crone
