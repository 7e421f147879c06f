#pragma once
// Measured frequency-response data: H(j omega_i) on a grid, interpolated in log frequency.

#include <optional>
#include <vector>

#include "crone/core/types.hpp"

namespace crest::crone {

class FrequencyData {
 public:
  // omega_rad_s strictly increasing and positive, values finite and non-zero. The phase is
  // unwrapped along the grid (consecutive points must differ by less than pi in phase, i.e. the
  // grid must be dense enough). Throws InvalidSpec otherwise.
  //
  // A measured phase is known up to whole turns; the first point's turn is resolved so that its
  // phase is nearest the low-frequency phase -integrators * 90 deg when the integrator count (the
  // plant's poles at the origin, 0..4) is declared, else slope * 90 deg, slope being the magnitude
  // slope over the data's first decade (Bode's gain-phase relation for a minimum-phase plant: a
  // mass line falls at -2 and sits at -180 deg, never at +180).
  FrequencyData(std::vector<double> omega_rad_s, std::vector<Complex> values,
                std::optional<int> integrators = std::nullopt);

  const std::vector<double>& omega_rad_s() const { return omega_; }
  const std::vector<Complex>& values() const { return values_; }

  // Interpolation linear in log(omega) of log|H| and of the unwrapped phase. Throws InvalidSpec
  // outside [omega_front, omega_back].
  Complex Evaluate(double omega_rad_s) const;
  double Magnitude(double omega_rad_s) const;
  double PhaseRad(double omega_rad_s) const;

 private:
  // Index i with omega_[i] <= omega <= omega_[i + 1] and the fraction in log(omega).
  std::pair<size_t, double> Locate(double omega_rad_s) const;

  std::vector<double> omega_;
  std::vector<Complex> values_;
  std::vector<double> log_magnitude_;
  std::vector<double> phase_;
};

}  // namespace crest::crone
