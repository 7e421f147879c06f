#pragma once
// Linear matrix inequalities solved with CSDP (Borchers 1999; Debian's libsdp).
//
//   minimise  c' y   subject to   F_b(y) = F_b0 + sum_i y_i F_bi  >= 0  for every block b
//
// which is CSDP's dual problem (sum y_i A_i - C = Z >= 0, minimise a'y) with A_i = F_i and
// C = -F_0. The solver's return code is reported as is; decide feasibility from the solution
// (margins, eigenvalues), never from the code alone.

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace crest::crone {

struct LmiBlock {
  Eigen::MatrixXd constant;  // F_b0, symmetric
  // F_bi, symmetric, one per variable (may be empty = 0)
  std::vector<Eigen::MatrixXd> coefficients;
};

struct SdpSolution {
  int csdp_code = -1;  // 0 solved, 1 primal infeasible, 2 dual infeasible, 3 partial, 4+ failures
  std::string csdp_status;
  Eigen::VectorXd y;
  double primal_objective = 0.0;
  double dual_objective = 0.0;
};

// Throws InvalidSpec when a coefficient is not square and symmetric of its block's size, or the
// objective's length differs from the number of variables. Thread-safe (CSDP runs under a lock,
// with its printing to stdout suppressed).
SdpSolution SolveLmi(const std::vector<LmiBlock>& blocks, const Eigen::VectorXd& objective);

}  // namespace crest::crone
