#pragma once
// A plant as the design sees it: a transfer function with delay, or measured frequency data.

#include <optional>

#include "crone/core/frequency_data.hpp"
#include "crone/core/zpk.hpp"

namespace crest::crone {

class Plant {
 public:
  // A model; its delay is part of the Zpk.
  static Plant FromModel(Zpk model);
  // Measured data, which contains the delay; delay_s is that delay, so that the design can remove
  // it when asked to design without it.
  static Plant FromData(FrequencyData measured, double delay_s);

  // The response at j omega, with or without the plant's delay.
  Complex Evaluate(double omega_rad_s, bool with_delay) const;
  double Magnitude(double omega_rad_s) const;
  // Continuous phase (see Zpk::PhaseRad), with or without the delay.
  double PhaseRad(double omega_rad_s, bool with_delay) const;

  double delay_s() const { return delay_s_; }
  // The model, when the plant was given as one (the time-domain simulation and the stability
  // certificate need it).
  const std::optional<Zpk>& model() const { return model_; }
  const std::optional<FrequencyData>& data() const { return data_; }

 private:
  std::optional<Zpk> model_;
  std::optional<FrequencyData> data_;
  double delay_s_ = 0.0;
};

}  // namespace crest::crone
