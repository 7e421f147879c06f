#include "crone/core/state_space.hpp"

#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

StateSpace RealizeSection(const Section& s) {
  StateSpace ss;
  if (s.den[0] != 0.0) {
    // Normalise to s^2 + a1 s + a2; d is the direct feedthrough, (r1 s + r0) the strictly
    // proper remainder.
    const double a1 = s.den[1] / s.den[0], a2 = s.den[2] / s.den[0];
    const double d = s.num[0] / s.den[0];
    const double r1 = s.num[1] / s.den[0] - d * a1;
    const double r0 = s.num[2] / s.den[0] - d * a2;
    // Companion form x1' = x2, x2' = -a2 x1 - a1 x2 + u, y = r0 x1 + r1 x2 + d u; with a2 > 0 the
    // first state is scaled by w = sqrt(a2): z1 = w x1.
    const double w = a2 > 0.0 ? std::sqrt(a2) : 1.0;
    ss.A = Eigen::MatrixXd{{0.0, w}, {-a2 / w, -a1}};
    ss.B = Eigen::MatrixXd{{0.0}, {1.0}};
    ss.C = Eigen::MatrixXd{{r0 / w, r1}};
    ss.D = Eigen::MatrixXd{{d}};
  } else if (s.den[1] != 0.0) {
    const double a0 = s.den[2] / s.den[1];
    const double d = s.num[1] / s.den[1];
    ss.A = Eigen::MatrixXd{{-a0}};
    ss.B = Eigen::MatrixXd{{1.0}};
    ss.C = Eigen::MatrixXd{{s.num[2] / s.den[1] - d * a0}};
    ss.D = Eigen::MatrixXd{{d}};
  } else {
    ss = StaticGain(s.num[2] / s.den[2]);
  }
  return ss;
}

}  // namespace

Complex StateSpace::Evaluate(double omega_rad_s) const {
  const int n = order();
  if (n == 0) return Complex(D(0, 0), 0.0);
  Eigen::MatrixXcd m =
      Complex(0.0, omega_rad_s) * Eigen::MatrixXcd::Identity(n, n) - A.cast<Complex>();
  Eigen::VectorXcd x = m.partialPivLu().solve(B.cast<Complex>());
  return (C.cast<Complex>() * x)(0, 0) + D(0, 0);
}

void StateSpace::Validate(const char* what) const {
  const int n = static_cast<int>(A.rows());
  std::ostringstream msg;
  if (A.cols() != n) {
    msg << what << ": A is " << A.rows() << "x" << A.cols() << ", not square";
  } else if (B.rows() != n || B.cols() != 1) {
    msg << what << ": B is " << B.rows() << "x" << B.cols() << ", expected " << n << "x1";
  } else if (C.rows() != 1 || C.cols() != n) {
    msg << what << ": C is " << C.rows() << "x" << C.cols() << ", expected 1x" << n;
  } else if (D.rows() != 1 || D.cols() != 1) {
    msg << what << ": D is " << D.rows() << "x" << D.cols() << ", expected 1x1";
  } else if (!A.allFinite() || !B.allFinite() || !C.allFinite() || !D.allFinite()) {
    msg << what << ": a matrix entry is not finite (NaN or inf)";
  } else {
    return;
  }
  throw InvalidSpec(msg.str());
}

StateSpace StaticGain(double gain) {
  return {Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 1), Eigen::MatrixXd(1, 0),
          Eigen::MatrixXd::Constant(1, 1, gain)};
}

StateSpace Series(const StateSpace& first, const StateSpace& second) {
  const int n1 = first.order(), n2 = second.order();
  StateSpace ss;
  ss.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  ss.A.topLeftCorner(n1, n1) = first.A;
  ss.A.bottomRightCorner(n2, n2) = second.A;
  ss.A.bottomLeftCorner(n2, n1) = second.B * first.C;
  ss.B = Eigen::MatrixXd(n1 + n2, 1);
  ss.B << first.B, second.B * first.D;
  ss.C = Eigen::MatrixXd(1, n1 + n2);
  ss.C << second.D * first.C, second.C;
  ss.D = second.D * first.D;
  return ss;
}

StateSpace Realize(const Cascade& cascade) {
  if (cascade.delay_s != 0.0) {
    throw InvalidSpec("a delay has no finite state-space realisation; approximate it first");
  }
  StateSpace ss = StaticGain(cascade.gain);
  for (const Section& s : cascade.sections) ss = Series(ss, RealizeSection(s));
  return ss;
}

}  // namespace crest::crone
