#pragma once
// Reset systems (eq. IDESore) and the convex p/gamma structure Sigma*_r of section III-A.

#include "crone/core/state_space.hpp"

namespace crest::crone {

// x' = A x + B e while e != 0;  x+ = A_rho x when e = 0;  u = C x + D e.
struct ResetSystem {
  StateSpace base;               // (A_r, B_r, C_r, D_r): the linear base system
  Eigen::MatrixXd reset_matrix;  // A_rho, n x n

  int order() const { return base.order(); }
  // Throws InvalidSpec naming `what` when the dimensions do not match or an entry is not finite.
  void Validate(const char* what) const;
};

// A reset system whose reset matrix is gamma·I (partial reset; gamma = 0 is full reset).
ResetSystem PartialReset(const StateSpace& base, double gamma);

// Sigma*_r: the parallel connection of a reset copy (reset matrix gamma·I, output weight 1 - p)
// and a linear copy (never reset, output weight p) of the same base, xi = [x_r; x_base]:
//   A = diag(A_r, A_r), B = [B_r; B_r], C = [(1 - p) C_r, p C_r], D = D_r,
//   A_rho = diag(gamma I, I).
// p = 1 or gamma = 1 is the linear base system; p = 0 and gamma = 0 is full reset. Note that p here
// is 1 - p_reset of the PI+CI literature, as in the paper. Throws InvalidSpec when gamma or p is
// outside [0, 1] or not finite.
ResetSystem ConvexReset(const StateSpace& base, double gamma, double p);
// The same with any reset matrix for the reset copy: A_rho = diag(reset_matrix, I).
ResetSystem ConvexReset(const StateSpace& base, const Eigen::MatrixXd& reset_matrix, double p);

// Checks that gamma and p are finite and in [0, 1]; `where` prefixes the message.
void ValidateResetFractions(double gamma, double p, const char* where);

}  // namespace crest::crone
