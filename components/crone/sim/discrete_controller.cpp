#include "crone/sim/discrete_controller.hpp"

#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {

DiscreteReset DiscretizeReset(const ResetSystem& system, double sample_time_s,
                              std::optional<double> prewarp_rad_s) {
  system.Validate("reset system");
  const int n = system.order();
  if (n > kMaxResetStates) {
    std::ostringstream msg;
    msg << "reset element has " << n << " states; at most " << kMaxResetStates << " are supported";
    throw InvalidSpec(msg.str());
  }
  const double c = TustinConstant(sample_time_s, prewarp_rad_s);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  DiscreteReset d;
  d.Ad = Eigen::MatrixXd(0, 0);
  d.Bd = Eigen::MatrixXd(0, 1);
  if (n > 0) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> m(I - system.base.A / c);
    d.Ad = m.solve(I + system.base.A / c);
    d.Bd = m.solve(system.base.B) / c;
  }
  d.C = system.base.C;
  d.D = system.base.D;
  d.reset_matrix = system.reset_matrix.size() == 0 ? Eigen::MatrixXd(I) : system.reset_matrix;
  return d;
}

DiscreteController Discretize(const CroneResetDesign& design, double sample_rate_hz,
                              std::optional<double> prewarp_hz) {
  if (!std::isfinite(sample_rate_hz) || sample_rate_hz <= 0.0) {
    std::ostringstream msg;
    msg << "sample_rate_hz = " << sample_rate_hz << " must be a positive number";
    throw InvalidSpec("sample_rate_hz", msg.str());
  }
  const double nyquist_hz = sample_rate_hz / 2.0;
  const Crone1Spec& s = design.spec;
  for (auto [key, hz] : {std::pair{"design.lag_corner_hz", s.lag_corner_hz},
                         std::pair{"design.lowpass_corner_hz", s.lowpass_corner_hz},
                         std::pair{"design.crossover_hz", s.crossover_hz}}) {
    if (hz >= nyquist_hz) {
      std::ostringstream msg;
      msg << key << " = " << hz << " Hz is not below the Nyquist frequency " << nyquist_hz
          << " Hz of sample_rate_hz = " << sample_rate_hz;
      throw InvalidSpec(key, msg.str());
    }
  }
  std::optional<double> prewarp_rad_s;
  if (prewarp_hz) {
    if (!std::isfinite(*prewarp_hz) || *prewarp_hz <= 0.0 || *prewarp_hz >= nyquist_hz) {
      std::ostringstream msg;
      msg << "discretization.prewarp_hz = " << *prewarp_hz << " must be in (0, " << nyquist_hz
          << ") Hz";
      throw InvalidSpec("discretization.prewarp_hz", msg.str());
    }
    prewarp_rad_s = HzToRadS(*prewarp_hz);
  }
  const double t = 1.0 / sample_rate_hz;
  DiscreteController c;
  c.sample_rate_hz = sample_rate_hz;
  c.prewarp_hz = prewarp_hz;
  c.nonreset = Tustin(ToCascade(design.nonreset), t, prewarp_rad_s);
  c.reset = DiscretizeReset(design.reset, t, prewarp_rad_s);
  c.strategy = design.reset_spec.strategy;
  c.reset_base = ResetBase(design.reset_spec.strategy, design.spec);
  c.gamma = design.reset_spec.gamma;
  c.p = design.reset_spec.p;
  return c;
}

DiscreteController WithResetFractions(const DiscreteController& controller, double gamma,
                                      double p) {
  if (controller.strategy == ResetStrategy::kNone) {
    throw InvalidSpec("reset.strategy",
                      "a controller without reset (strategy none) has no gamma or p to change");
  }
  DiscreteController c = controller;
  const std::optional<double> prewarp_rad_s =
      controller.prewarp_hz ? std::optional<double>(HzToRadS(*controller.prewarp_hz))
                            : std::nullopt;
  c.reset = DiscretizeReset(ConvexReset(controller.reset_base, gamma, p),
                            controller.sample_time_s(), prewarp_rad_s);
  c.gamma = gamma;
  c.p = p;
  return c;
}

void DiscreteResetElement::Configure(const DiscreteReset& reset) {
  if (reset.order() > kMaxResetStates) {
    std::ostringstream msg;
    msg << "reset element has " << reset.order() << " states; at most " << kMaxResetStates
        << " are supported";
    throw InvalidSpec(msg.str());
  }
  n_ = reset.order();
  UpdateMatrices(reset);
  ClearState();
}

bool DiscreteResetElement::UpdateMatrices(const DiscreteReset& reset) noexcept {
  if (reset.order() != n_) return false;
  d_ = reset.D(0, 0);
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      ad_[static_cast<size_t>(i * n_ + j)] = reset.Ad(i, j);
      reset_matrix_[static_cast<size_t>(i * n_ + j)] = reset.reset_matrix(i, j);
    }
    bd_[i] = reset.Bd(i, 0);
    c_[i] = reset.C(0, i);
  }
  for (int j = 0; j < n_; ++j) {
    double v = 0.0;
    for (int i = 0; i < n_; ++i) v += c_[i] * reset_matrix_[static_cast<size_t>(i * n_ + j)];
    c_reset_[j] = v;
  }
  return true;
}

void DiscreteResetElement::ClearState() noexcept {
  x_[0].fill(0.0);
  x_[1].fill(0.0);
  cur_ = 0;
  e_prev_ = 0.0;
  reset_fired_ = false;
}

double DiscreteResetElement::Step(double e) noexcept {
  // The usual orders get loops the compiler unrolls; every order does the same arithmetic in the
  // same order, so the result does not depend on which path ran.
  switch (n_) {
    case 1:
      return StepOrder<1>(e);
    case 2:
      return StepOrder<2>(e);
    case 3:
      return StepOrder<3>(e);
    case 4:
      return StepOrder<4>(e);
    default:
      return StepOrder<0>(e);
  }
}

template <int N>
double DiscreteResetElement::StepOrder(double e) noexcept {
  const int n = N > 0 ? N : n_;
  if (n > 0) {
    const double in = e_prev_ + e;
    const Vector& x = x_[cur_];
    Vector& next = x_[cur_ ^ 1];
    for (int i = 0; i < n; ++i) {
      double v = bd_[i] * in;
      for (int j = 0; j < n; ++j) v += ad_[static_cast<size_t>(i * n + j)] * x[j];
      next[i] = v;
    }
    // The jump x+ = A_rho x-, written over x_k (no longer needed), computed whether or not the
    // reset fires: which one becomes x_(k+1) is then a select, not a branch (near zero error the
    // reset fires at random and a branch would mispredict).
    Vector& jumped = x_[cur_];
    for (int i = 0; i < n; ++i) {
      double v = 0.0;
      for (int j = 0; j < n; ++j) v += reset_matrix_[static_cast<size_t>(i * n + j)] * next[j];
      jumped[i] = v;
    }
    // A sign change between e_(k-1) and e_k, or e_k = 0 (compared, not multiplied: a product of
    // two tiny errors can underflow to zero).
    reset_fired_ = (e == 0.0) | ((e > 0.0) & (e_prev_ < 0.0)) | ((e < 0.0) & (e_prev_ > 0.0));
    cur_ ^= reset_fired_ ? 0 : 1;
    // The output from x_(k+1) before the jump, through c or through c A_rho: it need not wait
    // for the jump and the select above (the loop's critical path runs through here).
    double u = d_ * e, u_jumped = d_ * e;
    for (int i = 0; i < n; ++i) {
      u += c_[i] * next[i];
      u_jumped += c_reset_[i] * next[i];
    }
    e_prev_ = e;
    return reset_fired_ ? u_jumped : u;
  }
  e_prev_ = e;
  return d_ * e;
}

void DiscreteResetElement::CopyStateFrom(const DiscreteResetElement& other) noexcept {
  if (other.n_ != n_) return;
  x_ = other.x_;
  cur_ = other.cur_;
  e_prev_ = other.e_prev_;
  reset_fired_ = other.reset_fired_;
}

void BiquadCascade::Configure(const DiscreteCascade& cascade) {
  cascade_ = cascade;
  gain_ = cascade.gain;
  stages_.clear();
  for (const DiscreteSection& s : cascade.sections) {
    stages_.push_back({s.b0, s.b1, s.b2, s.a1, s.a2, 0.0, 0.0, s.b2 != 0.0 || s.a2 != 0.0});
  }
}

void BiquadCascade::CopyStateFrom(const BiquadCascade& other) noexcept {
  if (!SameStructure(other)) return;
  for (size_t i = 0; i < stages_.size(); ++i) {
    stages_[i].w1 = other.stages_[i].w1;
    stages_[i].w2 = other.stages_[i].w2;
  }
}

void BiquadCascade::ClearState() noexcept {
  for (Stage& s : stages_) s.w1 = s.w2 = 0.0;
}

double BiquadCascade::Step(double x) noexcept {
  double v = gain_ * x;
  for (Stage& s : stages_) {
    const double y = s.b0 * v + s.w1;
    if (s.second_order) {
      s.w1 = s.b1 * v - s.a1 * y + s.w2;
      s.w2 = s.b2 * v - s.a2 * y;
    } else {
      s.w1 = s.b1 * v - s.a1 * y;  // b2 = a2 = 0, w2 = 0: the same arithmetic, less of it
    }
    v = y;
  }
  return v;
}

void DiscreteResetController::Configure(const DiscreteController& controller) {
  reset_.Configure(controller.reset);
  nonreset_.Configure(controller.nonreset);
}

void DiscreteResetController::ClearState() noexcept {
  reset_.ClearState();
  nonreset_.ClearState();
}

double DiscreteResetController::Step(double e) noexcept { return nonreset_.Step(reset_.Step(e)); }

Complex LinearResponse(const DiscreteController& controller, double omega_rad_s) {
  const DiscreteReset& r = controller.reset;
  const Complex zi = std::polar(1.0, -omega_rad_s * controller.sample_time_s());
  const int n = r.order();
  Complex reset = r.D.size() > 0 ? Complex(r.D(0, 0)) : Complex(1.0);
  if (n > 0) {
    const Eigen::MatrixXcd m = Eigen::MatrixXcd::Identity(n, n) - r.Ad.cast<Complex>() * zi;
    const Eigen::VectorXcd x = m.partialPivLu().solve(r.Bd.col(0).cast<Complex>() * (1.0 + zi));
    reset += (r.C.row(0).cast<Complex>() * x)(0);
  }
  return controller.nonreset.Evaluate(omega_rad_s) * reset;
}

std::vector<std::array<double, 6>> LinearSections(const DiscreteController& controller) {
  const DiscreteReset& r = controller.reset;
  const int n = r.order();
  if (n > 2) return {};
  std::vector<std::array<double, 6>> sos;
  // H_r(w) = D + C (I - Ad w)^-1 Bd (1 + w), w = z^-1. With adj(I - Ad w) = (1 - tr(Ad) w) I +
  // Ad w (n = 2; n = 1: 1), C adj Bd = c0 + c1 w; over det(I - Ad w) = 1 + a1 w + a2 w^2.
  const double d = r.D.size() > 0 ? r.D(0, 0) : 1.0;
  double a1 = 0.0, a2 = 0.0, c0 = 0.0, c1 = 0.0;
  if (n >= 1) {
    const double cb = (r.C.row(0) * r.Bd.col(0))(0);
    const double tr = r.Ad.trace();
    a1 = -tr;
    a2 = n == 2 ? r.Ad.determinant() : 0.0;
    c0 = cb;
    c1 = n == 2 ? (r.C.row(0) * r.Ad * r.Bd.col(0))(0) - tr * cb : 0.0;
  }
  // (c0 + c1 w)(1 + w) + d (1 + a1 w + a2 w^2)
  sos.push_back({d + c0, c0 + c1 + d * a1, c1 + d * a2, 1.0, a1, a2});
  for (const DiscreteSection& s : controller.nonreset.sections)
    sos.push_back({s.b0, s.b1, s.b2, 1.0, s.a1, s.a2});
  for (int i = 0; i < 3; ++i) sos.front()[static_cast<size_t>(i)] *= controller.nonreset.gain;
  return sos;
}

}  // namespace crest::crone
