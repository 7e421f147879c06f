#include "crone/df/reset_system.hpp"

#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {

void ResetSystem::Validate(const char* what) const {
  base.Validate(what);
  const int n = base.order();
  std::ostringstream msg;
  if (reset_matrix.rows() != n || reset_matrix.cols() != n) {
    msg << what << ": reset matrix is " << reset_matrix.rows() << "x" << reset_matrix.cols()
        << ", expected " << n << "x" << n;
  } else if (!reset_matrix.allFinite()) {
    msg << what << ": a reset matrix entry is not finite (NaN or inf)";
  } else {
    return;
  }
  throw InvalidSpec(msg.str());
}

void ValidateResetFractions(double gamma, double p, const char* where) {
  auto check = [where](double value, const char* name) {
    if (!std::isfinite(value) || value < 0.0 || value > 1.0) {
      std::ostringstream msg;
      msg << where << name << " = " << value << " outside [0, 1]";
      throw InvalidSpec(msg.str());
    }
  };
  check(gamma, "gamma");
  check(p, "p");
}

ResetSystem PartialReset(const StateSpace& base, double gamma) {
  ValidateResetFractions(gamma, 0.0, "");
  return {base, gamma * Eigen::MatrixXd::Identity(base.order(), base.order())};
}

ResetSystem ConvexReset(const StateSpace& base, double gamma, double p) {
  ValidateResetFractions(gamma, p, "");
  return ConvexReset(base, gamma * Eigen::MatrixXd::Identity(base.order(), base.order()), p);
}

ResetSystem ConvexReset(const StateSpace& base, const Eigen::MatrixXd& reset_matrix, double p) {
  ValidateResetFractions(0.0, p, "");
  ResetSystem{base, reset_matrix}.Validate("reset base system");
  const int n = base.order();
  ResetSystem r;
  r.base.A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  r.base.A.topLeftCorner(n, n) = base.A;
  r.base.A.bottomRightCorner(n, n) = base.A;
  r.base.B = Eigen::MatrixXd(2 * n, 1);
  r.base.B << base.B, base.B;
  r.base.C = Eigen::MatrixXd(1, 2 * n);
  r.base.C << (1.0 - p) * base.C, p * base.C;
  r.base.D = base.D;
  r.reset_matrix = Eigen::MatrixXd::Identity(2 * n, 2 * n);
  r.reset_matrix.topLeftCorner(n, n) = reset_matrix;
  return r;
}

}  // namespace crest::crone
