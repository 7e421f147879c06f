#include "crone/df/describing_function.hpp"

#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

void CheckFrequency(double omega_rad_s) {
  if (!std::isfinite(omega_rad_s) || omega_rad_s <= 0.0) {
    std::ostringstream msg;
    msg << "describing function frequency " << omega_rad_s << " rad/s must be positive";
    throw InvalidSpec(msg.str());
  }
}

void CheckStableBase(const ResetSystem& system) {
  if (system.order() == 0) return;
  const Eigen::VectorXcd eigenvalues = system.base.A.eigenvalues();
  const double scale = std::max(1.0, system.base.A.lpNorm<Eigen::Infinity>());
  for (const Complex& lambda : eigenvalues) {
    if (lambda.real() > 1e-9 * scale) {
      std::ostringstream msg;
      msg << "reset base system has an unstable pole at " << lambda
          << " rad/s; its describing function does not exist";
      throw InvalidSpec(msg.str());
    }
  }
}

// (j omega I - A)^-1 v
Eigen::VectorXcd Resolvent(const Eigen::MatrixXd& A, double omega_rad_s,
                           const Eigen::VectorXcd& v) {
  const int n = static_cast<int>(A.rows());
  Eigen::MatrixXcd m =
      Complex(0.0, omega_rad_s) * Eigen::MatrixXcd::Identity(n, n) - A.cast<Complex>();
  return m.partialPivLu().solve(v);
}

// Theta_D = (2 w^2/pi) Delta Delta_D^-1 (I - A_rho) Lambda^-1, without checks. Sets *singular
// when Delta_D or Lambda is numerically singular.
Eigen::MatrixXd ThetaDUnchecked(const ResetSystem& system, double omega_rad_s, bool* singular) {
  const int n = system.order();
  const Eigen::MatrixXd& A = system.base.A;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd E = (A * (kPi / omega_rad_s)).exp();
  const Eigen::MatrixXd delta = I + E;
  const Eigen::MatrixXd delta_d = I + system.reset_matrix * E;
  const Eigen::MatrixXd lambda = omega_rad_s * omega_rad_s * I + A * A;
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu_delta_d(delta_d), lu_lambda(lambda);
  if (singular) *singular = lu_delta_d.rcond() < 1e-13 || lu_lambda.rcond() < 1e-13;
  return (2.0 * omega_rad_s * omega_rad_s / kPi) * delta *
         lu_delta_d.solve(I - system.reset_matrix) * lu_lambda.inverse();
}

// H_1, H_3, ... without checks.
std::vector<Harmonic> HarmonicsUnchecked(const ResetSystem& system, double omega_rad_s,
                                         int max_harmonic, bool* singular) {
  std::vector<Harmonic> out;
  if (system.order() == 0) {
    out.push_back({1, Complex(system.base.D(0, 0), 0.0)});
    for (int n = 3; n <= max_harmonic; n += 2) out.push_back({n, Complex(0.0, 0.0)});
    return out;
  }
  const Eigen::MatrixXd theta = ThetaDUnchecked(system, omega_rad_s, singular);
  const Eigen::VectorXcd b = system.base.B.col(0).cast<Complex>();
  const Eigen::RowVectorXcd c = system.base.C.row(0).cast<Complex>();
  const Eigen::VectorXcd jtheta_b =
      Complex(0.0, 1.0) * (theta * system.base.B.col(0)).cast<Complex>();
  for (int n = 1; n <= max_harmonic; n += 2) {
    const double w = n * omega_rad_s;
    Complex h = c * Resolvent(system.base.A, w, n == 1 ? Eigen::VectorXcd(b + jtheta_b) : jtheta_b);
    if (n == 1) h += system.base.D(0, 0);
    out.push_back({n, h});
  }
  return out;
}

void ThrowIfSingular(bool singular, double omega_rad_s) {
  if (!singular) return;
  std::ostringstream msg;
  msg << "describing function is singular at " << RadSToHz(omega_rad_s)
      << " Hz (Delta_D = I + A_rho exp(pi A/omega) or Lambda = omega^2 I + A^2 is singular)";
  throw NumericalError(msg.str());
}

}  // namespace

void ValidateForDescribingFunction(const ResetSystem& system) {
  system.Validate("reset system");
  CheckStableBase(system);
}

Eigen::MatrixXd ThetaD(const ResetSystem& system, double omega_rad_s) {
  CheckFrequency(omega_rad_s);
  ValidateForDescribingFunction(system);
  bool singular = false;
  Eigen::MatrixXd theta = ThetaDUnchecked(system, omega_rad_s, &singular);
  ThrowIfSingular(singular, omega_rad_s);
  return theta;
}

Complex DescribingFunctionOfValidated(const ResetSystem& system, double omega_rad_s) {
  return HarmonicsUnchecked(system, omega_rad_s, 1, nullptr).front().h;
}

std::vector<Harmonic> Harmonics(const ResetSystem& system, double omega_rad_s, int max_harmonic) {
  if (max_harmonic < 1) {
    std::ostringstream msg;
    msg << "harmonics: the highest harmonic " << max_harmonic << " must be >= 1";
    throw InvalidSpec(msg.str());
  }
  CheckFrequency(omega_rad_s);
  ValidateForDescribingFunction(system);
  bool singular = false;
  std::vector<Harmonic> out = HarmonicsUnchecked(system, omega_rad_s, max_harmonic, &singular);
  ThrowIfSingular(singular, omega_rad_s);
  return out;
}

Complex DescribingFunction(const ResetSystem& system, double omega_rad_s) {
  return Harmonics(system, omega_rad_s, 1).front().h;
}

double PhaseLeadRad(const ResetSystem& system, double omega_rad_s) {
  return WrapPi(std::arg(DescribingFunction(system, omega_rad_s)) -
                std::arg(system.base.Evaluate(omega_rad_s)));
}

namespace closed_form {

double IntegratorPhaseLeadRad(double p, double gamma) {
  return std::atan(4.0 / kPi * (1.0 - p) * (1.0 - gamma) / (1.0 + gamma));
}

double ThetaDFirstOrder(double gamma, double omega_rad_s, double omega_b_rad_s) {
  const double e = std::exp(-kPi * omega_b_rad_s / omega_rad_s);
  const double w2 = omega_rad_s * omega_rad_s;
  return 2.0 * w2 / (kPi * (w2 + omega_b_rad_s * omega_b_rad_s)) * (1.0 + e) * (1.0 - gamma) /
         (1.0 + gamma * e);
}

double FirstOrderPhaseLeadRad(double omega_rad_s, double p, double gamma, double omega_b_rad_s) {
  return std::atan((1.0 - p) * ThetaDFirstOrder(gamma, omega_rad_s, omega_b_rad_s));
}

double LagPhaseLeadRad(double omega_rad_s, double p, double gamma, double omega_b_rad_s,
                       double omega_h_rad_s) {
  const double theta = ThetaDFirstOrder(gamma, omega_rad_s, omega_b_rad_s);
  const double k = 1.0 - omega_b_rad_s / omega_h_rad_s;
  const double y = omega_rad_s / omega_h_rad_s;
  return std::atan((1.0 - p) * theta * k / (1.0 + y * y + y * theta * k));
}

}  // namespace closed_form
}  // namespace crest::crone
