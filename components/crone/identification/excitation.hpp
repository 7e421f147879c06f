#pragma once
// n_k from an excitation plan (messages::ExcitationPlan, the plain struct the identifier
// publishes): the signal the controller adds at the sensor, and the segments an estimator reads
// each line over. No I/O; Set allocates, At does not.

#include <array>
#include <cstdint>
#include <vector>

#include "transport/messages.hpp"

namespace crest::crone {

// n_k from an excitation plan. Stepped sine (kind 1): line i runs settle + measure whole periods,
// the periods being whole numbers of samples. Multisine (kind 2 is the sweep, 3 the multisine):
// every line at once, line i at bin k_i of a period of period_samples,
//   n_k = amplitude sum_i scale_i sin(2 pi k_i m / N + phase_i),  m = (k - start) mod N,
// for `periods` periods, the first discard_periods of them to settle.
class Excitation {
 public:
  Excitation() = default;
  explicit Excitation(const messages::ExcitationPlan& plan, double sample_rate_hz) {
    Set(plan, sample_rate_hz);
  }
  // Throws InvalidSpec for a plan this generator cannot synthesise.
  void Set(const messages::ExcitationPlan& plan, double sample_rate_hz);
  // Inline for the common case (no excitation at k: outside the plan, or no plan), which is on the
  // controller's every step; the rest is out of line.
  double At(uint64_t k) const noexcept {
    if (lines_ == 0 || k < plan_.start_k || k >= end_k_) return 0.0;
    return Active(k);
  }
  // The first sample after the plan.
  uint64_t end_k() const { return end_k_; }
  // The segment line i is estimated over (stepped: one period of the line; multisine: one period
  // of the multisine), the line's cycles per segment (stepped 1, multisine k_i), the first sample
  // of its measurement and its length (whole segments).
  int64_t period_samples(int line) const {
    return multisine_ ? plan_.period_samples : period_[line];
  }
  int64_t cycles_per_segment(int line) const { return multisine_ ? bins_[line] : cycles_[line]; }
  uint64_t measure_start(int line) const {
    return multisine_ ? plan_.start_k + plan_.discard_periods * plan_.period_samples
                      : start_[line] + settle_samples_[line];
  }
  uint64_t measure_samples(int line) const {
    return multisine_ ? (plan_.periods - plan_.discard_periods) * plan_.period_samples
                      : measure_samples_[line];
  }
  int lines() const { return lines_; }
  bool multisine() const { return multisine_; }
  bool sweep() const { return sweep_; }
  // Sweep: samples per sweep and the first sample measured (after discard_periods sweeps).
  uint64_t sweep_samples() const { return sweep_samples_; }
  uint64_t sweep_measure_start() const {
    return plan_.start_k + plan_.discard_periods * sweep_samples_;
  }

  // Lines of up to this many samples per period are read from a table of one period (filled by
  // Set with the very expression At would evaluate: the values are the same to the bit); longer
  // ones call std::sin each sample.
  static constexpr int64_t kMaxTablePeriod = 1 << 16;

 private:
  double Active(uint64_t k) const noexcept;  // At, for k inside the plan

  messages::ExcitationPlan plan_{};
  int lines_ = 0;
  bool multisine_ = false;
  bool sweep_ = false;
  uint64_t sweep_samples_ = 0;
  double fs_ = 0.0;
  double sweep_rate_ = 0.0;  // log: ln(f1/f0) / T; linear: (f1 - f0) / T
  std::array<int64_t, messages::kMaxPlanLines> bins_{};  // multisine: k_i
  std::vector<double> table_;
  std::array<int64_t, messages::kMaxPlanLines> table_offset_{};  // -1: no table
  std::array<int64_t, messages::kMaxPlanLines> period_{};        // stepped: samples per segment
  // Stepped: cycles per segment (1 unless on a linear grid)
  std::array<int64_t, messages::kMaxPlanLines> cycles_{};
  std::array<uint64_t, messages::kMaxPlanLines> start_{}, settle_samples_{}, measure_samples_{};
  uint64_t end_k_ = 0;
};

}  // namespace crest::crone
