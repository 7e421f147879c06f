#include "support/paper.hpp"

#include <cmath>

namespace crest::test::paper {

double PlantPhaseRad(double omega_rad_s) {
  // 0.5474 / (146.3 - 0.5718 w^2 + j 0.95 w): minus the angle of the denominator, continuous
  // from 0 at DC through -90 deg at resonance to -180 deg.
  return -std::atan2(0.95 * omega_rad_s, 146.3 - 0.5718 * omega_rad_s * omega_rad_s);
}

crone::Complex Horner(const std::vector<double>& coefficients, double omega_rad_s) {
  const crone::Complex s(0.0, omega_rad_s);
  crone::Complex value(0.0, 0.0);
  for (double c : coefficients) value = value * s + c;
  return value;
}

}  // namespace crest::test::paper
