#include "crone/sim/discrete_plant.hpp"

#include <cmath>
#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

// (exp(A h), int_0^h exp(A s) ds B) from one exponential of the augmented matrix.
std::pair<Eigen::MatrixXd, Eigen::VectorXd> Hold(const Eigen::MatrixXd& a, const Eigen::VectorXd& b,
                                                 double h) {
  const int n = static_cast<int>(a.rows());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 1, n + 1);
  m.topLeftCorner(n, n) = a * h;
  m.topRightCorner(n, 1) = b * h;
  const Eigen::MatrixXd e = m.exp();
  return {e.topLeftCorner(n, n), e.topRightCorner(n, 1)};
}

}  // namespace

DiscretePlant::DiscretePlant(const Zpk& plant, double sample_time_s, int input_lead) {
  if (!(sample_time_s > 0.0) || !std::isfinite(sample_time_s)) {
    throw InvalidSpec("plant emulator: sample time must be positive");
  }
  if (plant.poles().empty())
    throw InvalidSpec("plant has no states: the emulator needs a dynamic plant");
  if (plant.relative_degree() < 1) {
    throw InvalidSpec(
        "plant must be strictly proper (its output cannot depend on the input of the same "
        "instant)");
  }
  const StateSpace ss = Realize(ToCascade(plant.WithoutDelay()));
  const double samples = plant.delay_s() / sample_time_s;
  delay_samples_ = static_cast<int>(std::floor(samples + 1e-9));
  delay_fraction_ = samples - delay_samples_;
  if (delay_fraction_ < 1e-9) delay_fraction_ = 0.0;
  const double t = sample_time_s, f = delay_fraction_;
  sample_time_s_ = sample_time_s;
  n_ = ss.order();
  if (n_ > kMaxOrder) {
    throw InvalidSpec("plant emulator: the plant has " + std::to_string(n_) + " states; at most " +
                      std::to_string(kMaxOrder) + " are supported");
  }
  const Eigen::VectorXd b = ss.B.col(0);
  const Eigen::MatrixXd phi = Hold(ss.A, b, t).first;
  const auto [phi_rest, int_rest] = Hold(ss.A, b, (1.0 - f) * t);
  const Eigen::VectorXd gamma_a = f > 0.0 ? Eigen::VectorXd(phi_rest * Hold(ss.A, b, f * t).second)
                                          : Eigen::VectorXd::Zero(b.size());
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) phi_[static_cast<size_t>(i * n_ + j)] = phi(i, j);
    gamma_a_[i] = gamma_a(i);
    gamma_b_[i] = int_rest(i);
    c_[i] = ss.C(0, i);
  }
  // A power-of-two ring: the index wraps with a mask, not a division. It must hold d + 2 inputs:
  // u_(k-d-1) .. u_k while Step runs, and the zeros before the first input; and the inputs pushed
  // ahead.
  if (input_lead < 0) throw InvalidSpec("plant emulator: input lead must be >= 0");
  uint64_t size = 1;
  while (size < static_cast<uint64_t>(delay_samples_) + 2 + static_cast<uint64_t>(input_lead))
    size *= 2;
  history_.assign(size, 0.0);
  mask_ = size - 1;
}

Complex DiscretePlant::FrequencyResponse(double omega_rad_s) const {
  const Complex z = std::polar(1.0, omega_rad_s * sample_time_s_);
  Eigen::MatrixXcd m(n_, n_);
  Eigen::VectorXcd g(n_);
  const Complex zd = std::pow(z, -delay_samples_);
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j)
      m(i, j) = (i == j ? z : Complex(0.0)) - phi_[static_cast<size_t>(i * n_ + j)];
    g(i) = (gamma_a_[i] / z + gamma_b_[i]) * zd;
  }
  const Eigen::VectorXcd x = m.partialPivLu().solve(g);
  Complex y(0.0);
  for (int i = 0; i < n_; ++i) y += c_[i] * x(i);
  return y;
}

double DiscretePlant::Output() const noexcept {
  double y = 0.0;
  const auto& x = x_[cur_];
  for (int i = 0; i < n_; ++i) y += c_[i] * x[i];
  return y;
}

void DiscretePlant::PushInput(double u) noexcept {
  history_[inputs_ & mask_] = u;
  ++inputs_;
}

void DiscretePlant::Advance() noexcept {
  // The usual orders get loops the compiler unrolls (same arithmetic, same order, same bits).
  switch (n_) {
    case 1:
      AdvanceOrder<1>();
      break;
    case 2:
      AdvanceOrder<2>();
      break;
    case 3:
      AdvanceOrder<3>();
      break;
    case 4:
      AdvanceOrder<4>();
      break;
    default:
      AdvanceOrder<0>();
      break;
  }
}

template <int N>
void DiscretePlant::AdvanceOrder() noexcept {
  const int n = N > 0 ? N : n_;
  // u_(k-d) and u_(k-d-1). Before the first inputs the indices wrap (unsigned) onto slots of the
  // ring that are still zero: the ring holds at least d + 2 inputs and no more than d + 1 have
  // been pushed by then.
  const uint64_t j = k_ - static_cast<uint64_t>(delay_samples_);
  const double u_d = history_[j & mask_];
  const double u_d1 = history_[(j - 1) & mask_];
  const auto& x = x_[cur_];
  auto& next = x_[cur_ ^ 1];
  for (int i = 0; i < n; ++i) {
    double v = gamma_b_[i] * u_d + gamma_a_[i] * u_d1;
    for (int jj = 0; jj < n; ++jj) v += phi_[static_cast<size_t>(i * n + jj)] * x[jj];
    next[i] = v;
  }
  cur_ ^= 1;
  ++k_;
}

void DiscretePlant::Reset() noexcept {
  x_ = {};
  cur_ = 0;
  std::fill(history_.begin(), history_.end(), 0.0);
  inputs_ = 0;
  k_ = 0;
}

}  // namespace crest::crone
