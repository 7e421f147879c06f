#include "crone/core/zpk.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

constexpr double kRealRootTolerance = 1e-12;

// Makes nearly-real roots real and checks that the complex ones come in conjugate pairs.
void CleanRoots(std::vector<Complex>& roots, const char* what) {
  for (Complex& r : roots) {
    if (!std::isfinite(r.real()) || !std::isfinite(r.imag())) {
      std::ostringstream msg;
      msg << "transfer function " << what << " " << r << " is not finite";
      throw InvalidSpec(msg.str());
    }
    if (std::abs(r.imag()) <= kRealRootTolerance * std::abs(r)) r = Complex(r.real(), 0.0);
  }
  std::vector<bool> used(roots.size(), false);
  for (size_t i = 0; i < roots.size(); ++i) {
    if (used[i] || roots[i].imag() == 0.0) continue;
    used[i] = true;
    bool found = false;
    for (size_t j = i + 1; j < roots.size() && !found; ++j) {
      if (used[j]) continue;
      if (std::abs(roots[j] - std::conj(roots[i])) <= 1e-9 * std::abs(roots[i])) {
        roots[j] = std::conj(roots[i]);
        used[j] = true;
        found = true;
      }
    }
    if (!found) {
      std::ostringstream msg;
      msg << "transfer function " << what << " " << roots[i] << " has no complex conjugate";
      throw InvalidSpec(msg.str());
    }
  }
}

std::vector<Complex> PolynomialRoots(std::vector<double> coefficients, const char* what) {
  for (double c : coefficients) {
    if (!std::isfinite(c)) {
      std::ostringstream msg;
      msg << what << " coefficient " << c << " is not finite";
      throw InvalidSpec(msg.str());
    }
  }
  auto first =
      std::find_if(coefficients.begin(), coefficients.end(), [](double c) { return c != 0.0; });
  coefficients.erase(coefficients.begin(), first);
  if (coefficients.empty()) throw InvalidSpec(std::string(what) + " is zero");
  const int degree = static_cast<int>(coefficients.size()) - 1;
  if (degree == 0) return {};
  // Eigenvalues of the companion matrix.
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(degree, degree);
  for (int i = 0; i < degree; ++i) companion(0, i) = -coefficients[i + 1] / coefficients[0];
  for (int i = 1; i < degree; ++i) companion(i, i - 1) = 1.0;
  Eigen::EigenSolver<Eigen::MatrixXd> solver(companion, false);
  std::vector<Complex> roots(solver.eigenvalues().data(), solver.eigenvalues().data() + degree);
  return roots;
}

double LeadingCoefficient(const std::vector<double>& coefficients) {
  for (double c : coefficients)
    if (c != 0.0) return c;
  return 0.0;
}

// Phase of the factor (1 - j omega / r), continuous in omega > 0 whenever Re r != 0: its imaginary
// part -omega Re(r)/|r|^2 keeps one sign, so it never crosses the branch cut.
double FactorPhase(const Complex& root, double omega_rad_s) {
  if (root == Complex(0.0, 0.0)) return kPi / 2.0;
  return std::arg(Complex(1.0, 0.0) - Complex(0.0, omega_rad_s) / root);
}

double FactorLogMagnitude(const Complex& root, double omega_rad_s) {
  return std::log(std::abs(Complex(0.0, omega_rad_s) - root));
}

}  // namespace

Zpk::Zpk(double gain, std::vector<Complex> zeros, std::vector<Complex> poles, double delay_s)
    : gain_(gain), zeros_(std::move(zeros)), poles_(std::move(poles)), delay_s_(delay_s) {
  if (!std::isfinite(gain_)) {
    std::ostringstream msg;
    msg << "transfer function gain " << gain_ << " is not finite";
    throw InvalidSpec(msg.str());
  }
  if (!std::isfinite(delay_s_) || delay_s_ < 0.0) {
    std::ostringstream msg;
    msg << "delay_s = " << delay_s_ << " must be finite and >= 0";
    throw InvalidSpec(msg.str());
  }
  CleanRoots(zeros_, "zero");
  CleanRoots(poles_, "pole");
}

Zpk Zpk::FromPolynomials(const std::vector<double>& numerator,
                         const std::vector<double>& denominator, double delay_s) {
  std::vector<Complex> zeros = PolynomialRoots(numerator, "numerator");
  std::vector<Complex> poles = PolynomialRoots(denominator, "denominator");
  return Zpk(LeadingCoefficient(numerator) / LeadingCoefficient(denominator), std::move(zeros),
             std::move(poles), delay_s);
}

Zpk Zpk::LeadFactor(double omega_rad_s) {
  return Zpk(1.0 / omega_rad_s, {Complex(-omega_rad_s, 0.0)}, {});
}

Zpk Zpk::LagFactor(double omega_rad_s) {
  return Zpk(omega_rad_s, {}, {Complex(-omega_rad_s, 0.0)});
}

double Zpk::NormalizedGain() const {
  // Products over conjugate pairs are real: (-r) for a real root, |r| for each member of a pair.
  auto scale = [](double value, const std::vector<Complex>& roots, bool invert) {
    for (const Complex& r : roots) {
      if (r == Complex(0.0, 0.0)) continue;
      const double factor = r.imag() == 0.0 ? -r.real() : std::abs(r);
      value = invert ? value / factor : value * factor;
    }
    return value;
  };
  return scale(scale(gain_, zeros_, false), poles_, true);
}

double Zpk::Magnitude(double omega_rad_s) const {
  double log_magnitude = std::log(std::abs(gain_));
  for (const Complex& z : zeros_) log_magnitude += FactorLogMagnitude(z, omega_rad_s);
  for (const Complex& p : poles_) log_magnitude -= FactorLogMagnitude(p, omega_rad_s);
  return std::exp(log_magnitude);
}

double Zpk::PhaseRad(double omega_rad_s) const {
  double phase = NormalizedGain() < 0.0 ? -kPi : 0.0;
  for (const Complex& z : zeros_) phase += FactorPhase(z, omega_rad_s);
  for (const Complex& p : poles_) phase -= FactorPhase(p, omega_rad_s);
  return phase - omega_rad_s * delay_s_;
}

Complex Zpk::Evaluate(double omega_rad_s) const {
  return std::polar(Magnitude(omega_rad_s), PhaseRad(omega_rad_s));
}

Zpk Zpk::WithoutDelay() const { return Zpk(gain_, zeros_, poles_, 0.0); }

Zpk Zpk::operator*(const Zpk& other) const {
  std::vector<Complex> zeros = zeros_;
  zeros.insert(zeros.end(), other.zeros_.begin(), other.zeros_.end());
  std::vector<Complex> poles = poles_;
  poles.insert(poles.end(), other.poles_.begin(), other.poles_.end());
  return Zpk(gain_ * other.gain_, std::move(zeros), std::move(poles), delay_s_ + other.delay_s_);
}

Zpk Zpk::operator*(double factor) const { return Zpk(gain_ * factor, zeros_, poles_, delay_s_); }

}  // namespace crest::crone
