#pragma once
// A plant with input delay, discretised exactly for a zero-order-hold input (the plant emulator's
// model and crest simulate's).
//
// With sample time T and delay tau = (d + f) T (d whole samples, 0 <= f < 1), the held input
// u_k acts on the plant over [(k + d + f) T, (k + d + f + 1) T), so over one sample
//   x_(k+1) = Phi x_k + Gamma_a u_(k-d-1) + Gamma_b u_(k-d)
//   Phi = exp(A T),  Gamma_b = int_0^((1-f) T) exp(A s) ds B,  Gamma_a = exp(A (1-f) T) int_0^(f T)
//   exp(A s) ds B
// (the modified z-transform; Gamma_a = 0 when the delay is whole samples, as the paper's 250 us
// is at 20 kHz). The integrals come from exponentials of [[A, B], [0, 0]]. y_k = C x_k: the plant
// must be strictly proper. Step() is allocation-free.

#include <array>
#include <cstdint>
#include <vector>

#include "crone/core/state_space.hpp"
#include "crone/core/zpk.hpp"

namespace crest::crone {

class DiscretePlant {
 public:
  DiscretePlant() = default;
  // Throws InvalidSpec for a plant that is not strictly proper, has no states, or a sample time
  // that is not positive. input_lead: how many inputs beyond k() + 1 may be pushed ahead of the
  // state (the lockstep emulator pushes a latency budget's D leading zeros before any command).
  DiscretePlant(const Zpk& plant, double sample_time_s, int input_lead = 0);

  // The output at the current sample (before Step): y_k = C x_k.
  double Output() const noexcept;
  // Applies the held input u_k over one sample: x_k -> x_(k+1). Same as PushInput(u); Advance().
  void Step(double u) noexcept {
    PushInput(u);
    Advance();
  }
  void Reset() noexcept;

  // The two halves of Step, for a caller that runs ahead of its inputs. The delay makes that
  // possible: x_(k+1) needs inputs up to u_(k-d) only, so the state may advance up to d samples
  // past the last input (the lockstep plant emulator publishes that far ahead, which pipelines a
  // distributed loop d samples deep). Both are exactly the arithmetic of Step.
  void PushInput(double u) noexcept;  // u_j, j = inputs(); at most k() + 1 + input_lead
  bool CanAdvance() const noexcept { return inputs_ + static_cast<uint64_t>(delay_samples_) > k_; }
  void Advance() noexcept;  // x_k -> x_(k+1); only when CanAdvance()
  uint64_t k() const { return k_; }
  uint64_t inputs() const { return inputs_; }

  // The transfer function of this discretisation at z = exp(j omega T), delay included:
  //   P(z) = C (zI - Phi)^-1 (Gamma_a z^-(d+1) + Gamma_b z^-d).
  // What the loop's analytic S and T are computed with (off the real-time path: it allocates).
  Complex FrequencyResponse(double omega_rad_s) const;
  double sample_time_s() const { return sample_time_s_; }

  int delay_samples() const { return delay_samples_; }
  double delay_fraction() const { return delay_fraction_; }
  int order() const { return n_; }

  // The largest plant order (the paper's stage is 2; resonances add 2 each).
  static constexpr int kMaxOrder = 16;

 private:
  // Plain arrays and loops over the actual order: for a handful of states this is several times
  // faster than a dynamic matrix-vector product (crest simulate runs it 10^7 times a second).
  template <int N>  // N = 0: any order
  void AdvanceOrder() noexcept;

  int n_ = 0;
  std::array<double, kMaxOrder * kMaxOrder> phi_{};  // row-major
  std::array<double, kMaxOrder> gamma_a_{}, gamma_b_{}, c_{};
  // Ping-pong state buffers: x_[cur_] is x_k; Step writes the other one and flips cur_.
  std::array<std::array<double, kMaxOrder>, 2> x_{};
  int cur_ = 0;
  int delay_samples_ = 0;
  double delay_fraction_ = 0.0;
  double sample_time_s_ = 0.0;
  // Inputs by absolute index: history_[j & mask_] is u_j.
  std::vector<double> history_;
  uint64_t mask_ = 0;
  uint64_t inputs_ = 0;  // inputs pushed
  uint64_t k_ = 0;       // the state is x_k
};

}  // namespace crest::crone
