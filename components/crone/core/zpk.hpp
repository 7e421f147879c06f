#pragma once
// Zero-pole-gain transfer functions with an optional pure delay.
//
// H(s) = k · prod(s - z_i) / prod(s - p_i) · exp(-s · delay_s)
//
// The roots are the representation: nothing here ever expands them into polynomial coefficients,
// because the controllers of the paper span 23 orders of magnitude in their coefficients. Frequency
// responses are evaluated factor by factor, in magnitude and in continuous (unwrapped) phase.

#include <vector>

#include "crone/core/types.hpp"

namespace crest::crone {

class Zpk {
 public:
  // The unit transfer function H(s) = 1.
  Zpk() = default;

  // Throws InvalidSpec when a root or the gain is not finite, when complex roots do not come in
  // conjugate pairs, or when delay_s is negative. Roots whose imaginary part is below 1e-12 of
  // their modulus are made real, so that roots found numerically pair up exactly.
  Zpk(double gain, std::vector<Complex> zeros, std::vector<Complex> poles, double delay_s = 0.0);

  // From polynomial coefficients, highest power first (e.g. {0.5718, 0.95, 146.3} is
  // 0.5718 s^2 + 0.95 s + 146.3). The roots are found once, here; use this for low-order plant
  // models given as coefficients, not to build controllers. Leading zero coefficients are ignored.
  static Zpk FromPolynomials(const std::vector<double>& numerator,
                             const std::vector<double>& denominator, double delay_s = 0.0);

  // (1 + s/omega_rad_s): a real zero at -omega_rad_s with unit DC gain.
  static Zpk LeadFactor(double omega_rad_s);
  // 1 / (1 + s/omega_rad_s): a real pole at -omega_rad_s with unit DC gain.
  static Zpk LagFactor(double omega_rad_s);

  double gain() const { return gain_; }
  const std::vector<Complex>& zeros() const { return zeros_; }
  const std::vector<Complex>& poles() const { return poles_; }
  double delay_s() const { return delay_s_; }

  // Number of poles minus number of zeros.
  int relative_degree() const { return static_cast<int>(poles_.size() - zeros_.size()); }

  // H(j omega), delay included.
  Complex Evaluate(double omega_rad_s) const;
  double Magnitude(double omega_rad_s) const;

  // Continuous phase of H(j omega) for omega > 0, delay included. It is the sum of the phases of
  // the factors, each continuous in omega: pi/2 per root at the origin, arg(1 - j omega / r) per
  // other root r, -omega * delay_s for the delay, and the phase of the low-frequency gain
  // k·prod(-z)/prod(-p) over the non-origin roots (0 when positive, -pi when negative).
  double PhaseRad(double omega_rad_s) const;

  // The same transfer function without its delay.
  Zpk WithoutDelay() const;
  // Series connection: roots and delays add, gains multiply.
  Zpk operator*(const Zpk& other) const;
  // Scales the gain.
  Zpk operator*(double factor) const;

  // k·prod(-z)/prod(-p) over the roots not at the origin: the gain of the factors written as
  // (1 - s/r), i.e. the DC gain when there are no roots at the origin.
  double NormalizedGain() const;

 private:
  double gain_ = 1.0;
  std::vector<Complex> zeros_;
  std::vector<Complex> poles_;
  double delay_s_ = 0.0;
};

}  // namespace crest::crone
