#pragma once
// Cascades of first- and second-order sections, continuous and discrete.
//
// A Zpk is implemented as gain · prod(section_i). Every section is a real factor of order one or
// two whose coefficients stay near unity: a root r != 0 enters as (1 - s/r), a conjugate pair as (1
// - 2 Re(r)/|r|^2 s + s^2/|r|^2), a root at the origin as s. High-order polynomials are never
// formed.

#include <array>
#include <optional>
#include <vector>

#include "crone/core/zpk.hpp"

namespace crest::crone {

// (num[0] s^2 + num[1] s + num[2]) / (den[0] s^2 + den[1] s + den[2]).
// A first-order section has num[0] = den[0] = 0. Every section is proper.
struct Section {
  std::array<double, 3> num{0.0, 0.0, 1.0};
  std::array<double, 3> den{0.0, 0.0, 1.0};

  int order() const { return den[0] != 0.0 ? 2 : (den[1] != 0.0 ? 1 : 0); }
  Complex Evaluate(double omega_rad_s) const;
};

struct Cascade {
  double gain = 1.0;
  std::vector<Section> sections;
  double delay_s = 0.0;

  int order() const;
  Complex Evaluate(double omega_rad_s) const;
};

// Groups conjugate pairs into second-order sections and pairs each zero group with the pole group
// nearest in log-modulus that can take it, so that every section is proper. Throws InvalidSpec when
// the transfer function is improper (more zeros than poles).
Cascade ToCascade(const Zpk& zpk);

// H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
struct DiscreteSection {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;
  double a1 = 0.0, a2 = 0.0;

  Complex Evaluate(double omega_rad_s, double sample_time_s) const;
};

struct DiscreteCascade {
  double gain = 1.0;
  std::vector<DiscreteSection> sections;
  double sample_time_s = 0.0;

  // H(exp(j omega T)).
  Complex Evaluate(double omega_rad_s) const;
};

// The Tustin substitution s = c (1 - z^-1)/(1 + z^-1) used by every discretisation in crest:
// c = 2/T, or with prewarping at omega_p, c = omega_p / tan(omega_p T / 2) so that the discrete
// response equals the continuous one exactly at omega_p.
double TustinConstant(double sample_time_s, std::optional<double> prewarp_rad_s);

// Tustin per section; the delay is not part of a controller and must be zero.
DiscreteCascade Tustin(const Cascade& cascade, double sample_time_s,
                       std::optional<double> prewarp_rad_s = std::nullopt);

}  // namespace crest::crone
