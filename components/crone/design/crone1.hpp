#pragma once
// CRONE-1 reset control design (the paper's sections II-A and III).
//
// C_F(s) = C0 (1 + w_I/s)^n_I ((1 + s/w_b)/(1 + s/w_h))^nu (1 + s/w_F)^-n_F      eq. (Cf)
//
// split into a linear part Sigma_nr and a reset part Sigma_r for one of three strategies:
//   integrator: Sigma_r = w_I/s,
//               Sigma_nr = (w_I/s)^(n_I-1) C0 (1 + s/w_I)^n_I (...)^nu (1 + s/w_F)^-n_F
//   fof:        Sigma_r = 1/(1 + s/w_b),
//               Sigma_nr = (1 + s/w_b)^(nu+1)/(1 + s/w_h)^nu C0 (1 + w_I/s)^n_I (1 + s/w_F)^-n_F
//               (the paper prints the first factor as (1 + s/w_h)^nu/(1 + s/w_h)^(nu+1), a typo:
//               only this form makes Sigma_nr Sigma_r equal C_F; it is implemented as
//               Oustaloup(nu + 1) (1 + s/w_h))
//   lag:        Sigma_r = (1 + s/w_h)/(1 + s/w_b),
//               Sigma_nr = ((1 + s/w_b)/(1 + s/w_h))^(nu+1) C0 (1 + w_I/s)^n_I (1 + s/w_F)^-n_F
// Sigma_r is used through the convex p/gamma structure Sigma*_r (ConvexReset). The fractional
// factor is approximated with Oustaloup's N cells. The order follows from the phase-margin spec:
//   nu = (-pi + M_phi - arg G(j w_cg) + n_F atan(w_cg/w_F) + n_I (pi/2 - atan(w_cg/w_I)) - Phi_r)
//        / (atan(w_cg/w_b) - atan(w_cg/w_h))                                      eqs. (alpha),
//        (nu*)
// with Phi_r = 0 for the linear design (eq. alpha) and the describing-function phase lead of
// Sigma*_r at w_cg for the reset design (eq. nu*). C0 makes the loop gain one at w_cg.

#include <optional>
#include <string_view>

#include "crone/core/plant.hpp"
#include "crone/df/reset_system.hpp"

namespace crest::crone {

enum class ResetStrategy { kNone, kIntegrator, kFirstOrderFilter, kLag };
enum class C0Gain { kDescribingFunction, kLinear };

// "none", "integrator", "fof", "lag"
std::string_view ToString(ResetStrategy strategy);
std::optional<ResetStrategy> ParseResetStrategy(std::string_view name);
// "describing_function", "linear"
std::string_view ToString(C0Gain gain);
std::optional<C0Gain> ParseC0Gain(std::string_view name);

// The loop-shaping spec. Defaults are the paper's Table I. Frequencies in Hz, as in a lab notebook.
struct Crone1Spec {
  double phase_margin_deg = 55.0;      // M_phi
  double crossover_hz = 100.0;         // w_cg
  double lead_corner_hz = 12.5;        // w_b
  double lag_corner_hz = 800.0;        // w_h
  double integrator_corner_hz = 8.33;  // w_I
  double lowpass_corner_hz = 1200.0;   // w_F
  int integrator_order = 1;            // n_I
  int lowpass_order = 1;               // n_F
  int oustaloup_cells = 4;             // N
  // Use the plant phase with its delay in eq. (alpha). The paper designs without it (false), which
  // is what reproduces its eq. (cronereset2); the analysis always uses the delay.
  bool include_delay_in_design = false;
  // Gain used for C0: the describing-function gain of Sigma*_r at w_cg (reproduces the paper) or
  // its linear base gain.
  C0Gain c0_gain = C0Gain::kDescribingFunction;
  // Multiplies C0 after it is chosen for unit loop gain at w_cg (gain-margin and robustness
  // studies); 1 leaves the design as specified.
  double gain_factor = 1.0;

  // Throws InvalidSpec naming the key ("design.lead_corner_hz") and value.
  void Validate() const;
};

struct ResetSpec {
  ResetStrategy strategy = ResetStrategy::kNone;
  double gamma = 0.0;  // reset fraction, A_rho = gamma I
  double p = 1.0;      // linear share of Sigma*_r (p = 1 - p_reset)

  void Validate() const;
};

// eq. (alpha) (phase_lead_rad = 0) and eq. (nu*): the fractional order for a plant phase
// (continuous, rad) at w_cg and a reset phase lead Phi_r(w_cg).
double FractionalOrder(const Crone1Spec& spec, double plant_phase_rad, double phase_lead_rad);

// The linear base of Sigma_r for a strategy, as a one-state system and as a transfer function
// (zero states and unit gain for kNone).
StateSpace ResetBase(ResetStrategy strategy, const Crone1Spec& spec);
Zpk ResetBaseTransferFunction(ResetStrategy strategy, const Crone1Spec& spec);

// Sigma_nr / C0 for a strategy and order nu: everything but the reset part and the gain, with the
// fractional factor approximated by Oustaloup. Throws InvalidSpec when the strategy does not fit
// the spec (integrator reset with n_I = 0, an improper Sigma_nr) or the order exceeds the cells.
Zpk NonresetPart(ResetStrategy strategy, const Crone1Spec& spec, double nu);

// The exponent that the Oustaloup factor of Sigma_nr carries: nu, or nu + 1 for fof and lag.
double OustaloupExponent(ResetStrategy strategy, double nu);

struct CroneResetDesign {
  Crone1Spec spec;
  ResetSpec reset_spec;
  double nu_linear = 0.0;       // eq. (alpha), no reset
  double nu = 0.0;              // the order used: eq. (nu*) with Phi_r (= nu_linear for kNone)
  double phase_lead_rad = 0.0;  // Phi_r(w_cg)
  double c0 = 0.0;
  double oustaloup_exponent = 0.0;
  double oustaloup_phase_ripple_rad = 0.0;
  Zpk nonreset;       // Sigma_nr, C0 included
  Zpk reset_base_tf;  // the linear base of Sigma_r
  ResetSystem reset;  // Sigma*_r

  // The describing function of Sigma*_r (its linear response for kNone). Assumes the design came
  // from DesignCroneReset, which validated the reset part.
  Complex ResetResponse(double omega_rad_s) const;
  // Sigma_nr(j omega) times ResetResponse: the controller's describing function.
  Complex ControllerResponse(double omega_rad_s) const;
  // Both at once (one describing-function evaluation): value and continuous phase of the
  // controller's describing function; the reset part's phase is its base phase plus Phi_r.
  std::pair<Complex, double> ControllerResponseAndPhase(double omega_rad_s) const;
};

// The full design for a plant: order, phase lead, C0 and the two parts.
CroneResetDesign DesignCroneReset(const Plant& plant, const Crone1Spec& spec,
                                  const ResetSpec& reset);

}  // namespace crest::crone
