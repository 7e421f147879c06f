#include "crone/core/frequency_data.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "common/errors.hpp"

namespace crest::crone {

FrequencyData::FrequencyData(std::vector<double> omega_rad_s, std::vector<Complex> values,
                             std::optional<int> integrators)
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
  if (integrators && (*integrators < 0 || *integrators > 4)) {
    throw InvalidSpec("frequency data: integrators = " + std::to_string(*integrators) +
                      " must be in 0..4");
  }
  log_magnitude_.reserve(values_.size());
  phase_.reserve(values_.size());
  for (const Complex& v : values_) log_magnitude_.push_back(std::log(std::abs(v)));
  // The first point's turn: nearest the phase its integrators, or the magnitude's slope over the
  // first decade, say it has at low frequency.
  size_t j = 1;
  while (j + 1 < omega_.size() && omega_[j + 1] <= 10.0 * omega_[0]) ++j;
  const double slope = (log_magnitude_[j] - log_magnitude_[0]) / std::log(omega_[j] / omega_[0]);
  const double expected = integrators ? -*integrators * kPi / 2.0 : slope * kPi / 2.0;
  const double first = std::arg(values_[0]);
  phase_.push_back(first + 2.0 * kPi * std::round((expected - first) / (2.0 * kPi)));
  for (size_t i = 1; i < values_.size(); ++i)
    phase_.push_back(phase_.back() + WrapPi(std::arg(values_[i]) - phase_.back()));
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
