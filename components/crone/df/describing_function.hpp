#pragma once
// The describing function of a reset system (Guo, Wang and Xie 2009; the paper's eqs. DF and
// thetad) and its odd higher-order harmonics (HOSIDF).
//
// For the input e(t) = sin(omega t) the reset system resets at every zero crossing of e and reaches
// a periodic steady state whose output contains the odd harmonics of omega only. With
//   Lambda = omega^2 I + A^2,  Delta = I + exp(pi A / omega),  Delta_D = I + A_rho exp(pi A /
//   omega)
// the paper's eq. (thetad), Theta_D = -(2 omega^2/pi) Delta (Gamma_D - Lambda^-1) with Guo's
// Gamma_D = Delta_D^-1 A_rho Delta Lambda^-1, simplifies to
//   Theta_D = (2 omega^2 / pi) Delta Delta_D^-1 (I - A_rho) Lambda^-1,
// which is what is computed (no cancellation when A_rho is close to I; Theta_D = 0 exactly for
// A_rho = I). The steady-state harmonics of the output, as complex amplitudes H_n with
// u(t) = sum_n |H_n| sin(n omega t + arg H_n), are
//   H_1 = C (j omega I - A)^-1 (I + j Theta_D) B + D          (the describing function, eq. DF)
//   H_n = C (j n omega I - A)^-1 j Theta_D B,  n = 3, 5, ...   (HOSIDF)
// Note that (I + j Theta_D) sits between (j omega I - A)^-1 and B; the paper's eq. (DF) writes it
// after B, which only makes sense for one state. Even harmonics are zero.

#include <vector>

#include "crone/df/reset_system.hpp"

namespace crest::crone {

// Theta_D(omega) of eq. (thetad). Throws InvalidSpec for omega <= 0 or a base system with unstable
// poles, NumericalError when Delta_D or Lambda is singular at omega.
Eigen::MatrixXd ThetaD(const ResetSystem& system, double omega_rad_s);

// H_1: the describing function at omega.
Complex DescribingFunction(const ResetSystem& system, double omega_rad_s);

struct Harmonic {
  int n;      // 1, 3, 5, ...
  Complex h;  // complex amplitude relative to the input amplitude
};
// H_1, H_3, ..., H_max_harmonic (max_harmonic >= 1; even values round down).
std::vector<Harmonic> Harmonics(const ResetSystem& system, double omega_rad_s, int max_harmonic);

// Phi_r(omega) = arg G_DF(j omega) - arg G_base(j omega), in (-pi, pi].
double PhaseLeadRad(const ResetSystem& system, double omega_rad_s);

// Checks once what every function above checks on each call: a valid system with a stable base.
// Throws InvalidSpec.
void ValidateForDescribingFunction(const ResetSystem& system);

// The describing function of a system already validated by ValidateForDescribingFunction, for
// frequency sweeps: no re-validation, and a singular Delta_D or Lambda gives a non-finite result
// instead of an exception. omega must be positive.
Complex DescribingFunctionOfValidated(const ResetSystem& system, double omega_rad_s);

// The paper's closed forms, as printed, for cross-checks.
namespace closed_form {

// eq. (phiint): arctan(4/pi (1 - p) (1 - gamma)/(1 + gamma)); exact for the reset integrator.
double IntegratorPhaseLeadRad(double p, double gamma);

// Theta_D of eq. (thetad) for the one-state base A = -omega_b (omega_b = 0 is the integrator):
// (2 omega^2 / (pi (omega^2 + omega_b^2))) (1 + E)(1 - gamma)/(1 + gamma E), E = exp(-pi
// omega_b/omega).
double ThetaDFirstOrder(double gamma, double omega_rad_s, double omega_b_rad_s);

// eq. (philag): arctan((1 - p) Theta_D); exact for the first-order reset element 1/(1 + s/omega_b).
double FirstOrderPhaseLeadRad(double omega_rad_s, double p, double gamma, double omega_b_rad_s);

// eq. (phill) as printed. Exact for p = 0 and p = 1 only: the exact phase lead of the lag element
// (1 + s/omega_h)/(1 + s/omega_b) has (1 - p) Theta_D, not Theta_D, in the last denominator term.
double LagPhaseLeadRad(double omega_rad_s, double p, double gamma, double omega_b_rad_s,
                       double omega_h_rad_s);

}  // namespace closed_form
}  // namespace crest::crone
