#pragma once
// Oustaloup's recursive approximation of the band-limited fractional element
//   ((1 + s/omega_b)/(1 + s/omega_h))^a
// with N cells (Oustaloup 1991; Sabatier et al. 2015, the CRONE convention used by the paper):
//   r = omega_h/omega_b,  alpha = r^(a/N),  eta = r^((1 - a)/N),
//   omega'_1 = omega_b sqrt(eta),  omega_i = alpha omega'_i,  omega'_(i+1) = eta omega_i,
//   H(s) = prod_(i=1..N) (1 + s/omega'_i) / (1 + s/omega_i).
// H has unit DC gain and high-frequency gain r^a, exactly like the element it approximates, and is
// symmetric about sqrt(omega_b omega_h) on the log scale, where |H| = r^(a/2) for every N. Its
// phase ripples about the exact phase a(atan(omega/omega_b) - atan(omega/omega_h)); the ripple
// shrinks as N grows (OustaloupPhaseRipple). a may be any real with |a| < N, including a > 1 (the
// lag and first-order-filter strategies approximate an order nu* + 1); a < 0 places each pole
// before its zero.

#include "crone/core/zpk.hpp"

namespace crest::crone {

// Throws InvalidSpec when omega_b >= omega_h, a corner is not positive, cells < 1, or |a| >= cells
// (N cells can carry at most an order below N).
Zpk Oustaloup(double a, double omega_b_rad_s, double omega_h_rad_s, int cells);

// The largest |arg H - a(atan(w/omega_b) - atan(w/omega_h))| over [omega_b, omega_h] (log grid).
double OustaloupPhaseRipple(double a, double omega_b_rad_s, double omega_h_rad_s, int cells);

}  // namespace crest::crone
