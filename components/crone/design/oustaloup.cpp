#include "crone/design/oustaloup.hpp"

#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {

Zpk Oustaloup(double a, double omega_b_rad_s, double omega_h_rad_s, int cells) {
  std::ostringstream msg;
  if (!(omega_b_rad_s > 0.0) || !std::isfinite(omega_h_rad_s) || !(omega_b_rad_s < omega_h_rad_s)) {
    msg << "Oustaloup band [" << omega_b_rad_s << ", " << omega_h_rad_s
        << "] rad/s must satisfy 0 < omega_b < omega_h";
    throw InvalidSpec(msg.str());
  }
  if (cells < 1) {
    msg << "Oustaloup cells = " << cells << " must be >= 1";
    throw InvalidSpec("design.oustaloup_cells", msg.str());
  }
  if (!std::isfinite(a) || std::abs(a) >= cells) {
    msg << "fractional order " << a << " is beyond what " << cells
        << " Oustaloup cells can carry (|order| must be below the number of cells)";
    throw InvalidSpec("design.oustaloup_cells", msg.str());
  }
  const double r = omega_h_rad_s / omega_b_rad_s;
  const double alpha = std::pow(r, a / cells);
  const double eta = std::pow(r, (1.0 - a) / cells);
  std::vector<Complex> zeros, poles;
  double zero = omega_b_rad_s * std::sqrt(eta);
  double gain = 1.0;
  for (int i = 0; i < cells; ++i) {
    const double pole = alpha * zero;
    zeros.emplace_back(-zero, 0.0);
    poles.emplace_back(-pole, 0.0);
    gain *= pole / zero;  // (1 + s/z)/(1 + s/p) = (p/z)(s + z)/(s + p)
    zero = eta * pole;
  }
  return Zpk(gain, std::move(zeros), std::move(poles));
}

double OustaloupPhaseRipple(double a, double omega_b_rad_s, double omega_h_rad_s, int cells) {
  const Zpk h = Oustaloup(a, omega_b_rad_s, omega_h_rad_s, cells);
  constexpr int kPoints = 400;
  const double log_span = std::log(omega_h_rad_s / omega_b_rad_s);
  double ripple = 0.0;
  for (int i = 0; i <= kPoints; ++i) {
    const double w = omega_b_rad_s * std::exp(log_span * i / kPoints);
    const double exact = a * (std::atan(w / omega_b_rad_s) - std::atan(w / omega_h_rad_s));
    ripple = std::max(ripple, std::abs(h.PhaseRad(w) - exact));
  }
  return ripple;
}

}  // namespace crest::crone
