#include "crone/identification/excitation.hpp"

#include <cmath>
#include <string>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crone/core/types.hpp"

namespace crest::crone {

namespace {

// Line `line` at sample m of its segment of `period` samples holding `cycles` of its cycles; the
// phase index is reduced in integers so that every segment is the same to the bit.
double SineOfLine(const messages::ExcitationPlan& plan, int line, int64_t m, int64_t period,
                  int64_t cycles) {
  return plan.amplitude_m * plan.amplitude_scale[line] *
         std::sin(kTwoPi * static_cast<double>((cycles * m) % period) /
                      static_cast<double>(period) +
                  plan.phase_rad[line]);
}

}  // namespace

void Excitation::Set(const messages::ExcitationPlan& plan, double sample_rate_hz) {
  plan_ = plan;
  lines_ = 0;
  multisine_ = false;
  sweep_ = false;
  end_k_ = plan.start_k;
  table_.clear();
  if (plan.kind == messages::PlanKind::kNone) return;
  if (plan.kind == messages::PlanKind::kSweptSine) {
    const double f0 = plan.sweep_start_hz, f1 = plan.sweep_end_hz, t = plan.sweep_duration_s;
    if (!(f0 > 0.0) || !(f1 > f0) || !(f1 < sample_rate_hz / 2.0) || !(t > 0.0) ||
        plan.periods <= plan.discard_periods) {
      throw InvalidSpec(
          "excitation plan: a sweep needs 0 < start < end < Nyquist, a positive duration and more "
          "sweeps than it discards");
    }
    sweep_ = true;
    lines_ = 1;
    fs_ = sample_rate_hz;
    sweep_samples_ = static_cast<uint64_t>(std::llround(t * sample_rate_hz));
    sweep_rate_ =
        plan.sweep_law == messages::SweepLaw::kLogarithmic ? std::log(f1 / f0) / t : (f1 - f0) / t;
    end_k_ = plan.start_k + static_cast<uint64_t>(plan.periods) * sweep_samples_;
    return;
  }
  if (plan.kind == messages::PlanKind::kMultisine) {
    const int64_t n = static_cast<int64_t>(plan.period_samples);
    if (n < 2 || n > (int64_t{1} << 22) || plan.lines == 0 ||
        plan.periods <= plan.discard_periods) {
      throw InvalidSpec(
          "excitation plan: a multisine needs 2 .. 2^22 samples per period, lines, and more "
          "periods than it discards");
    }
    multisine_ = true;
    lines_ = static_cast<int>(plan.lines);
    table_.assign(static_cast<size_t>(n), 0.0);
    for (int i = 0; i < lines_; ++i) {
      const double bins = plan.frequency_hz[i] * static_cast<double>(n) / sample_rate_hz;
      bins_[i] = std::llround(bins);
      if (bins_[i] < 1 || 2 * bins_[i] >= n ||
          std::abs(bins - static_cast<double>(bins_[i])) > 1e-6) {
        throw InvalidSpec("excitation plan line " + std::to_string(i) + ": " +
                          FormatNumber(plan.frequency_hz[i]) +
                          " Hz is not a bin of the multisine period below Nyquist");
      }
      // The phase index in integers (k_i m mod N) keeps every period identical to the last bit.
      for (int64_t m = 0; m < n; ++m) {
        table_[static_cast<size_t>(m)] +=
            plan.amplitude_m * plan.amplitude_scale[i] *
            std::sin(kTwoPi * static_cast<double>((bins_[i] * m) % n) / static_cast<double>(n) +
                     plan.phase_rad[i]);
      }
    }
    end_k_ = plan.start_k + static_cast<uint64_t>(plan.periods) * plan.period_samples;
    return;
  }
  if (plan.kind != messages::PlanKind::kSteppedSine) {
    throw InvalidSpec(
        "excitation plan kind " + std::to_string(static_cast<int>(plan.kind)) +
        " cannot be synthesised by this controller (stepped sine and multisine only)");
  }
  lines_ = static_cast<int>(plan.lines);
  uint64_t at = plan.start_k;
  for (int i = 0; i < lines_; ++i) {
    if (plan.period_samples > 0) {
      // A linear grid: every line is a whole number of cycles in a segment of period_samples.
      period_[i] = static_cast<int64_t>(plan.period_samples);
      const double cycles = plan.frequency_hz[i] * static_cast<double>(period_[i]) / sample_rate_hz;
      cycles_[i] = std::llround(cycles);
      if (cycles_[i] < 1 || 2 * cycles_[i] >= period_[i] ||
          std::abs(cycles - static_cast<double>(cycles_[i])) > 1e-6) {
        throw InvalidSpec("excitation plan line " + std::to_string(i) + ": " +
                          FormatNumber(plan.frequency_hz[i]) +
                          " Hz is not a whole number of cycles in " + std::to_string(period_[i]) +
                          " samples below Nyquist");
      }
    } else {
      const double samples = sample_rate_hz / plan.frequency_hz[i];
      period_[i] = std::llround(samples);
      cycles_[i] = 1;
      if (period_[i] < 2 || std::abs(samples - static_cast<double>(period_[i])) > 1e-9 * samples) {
        throw InvalidSpec("excitation plan line " + std::to_string(i) + ": " +
                          FormatNumber(plan.frequency_hz[i]) +
                          " Hz is not a whole number of samples per period at " +
                          FormatNumber(sample_rate_hz) + " Hz");
      }
    }
    start_[i] = at;
    const uint32_t settle =
        plan.line_settle_cycles[i] > 0 ? plan.line_settle_cycles[i] : plan.settle_cycles;
    const uint32_t measure =
        plan.line_measure_cycles[i] > 0 ? plan.line_measure_cycles[i] : plan.measure_cycles;
    settle_samples_[i] = static_cast<uint64_t>(settle) * static_cast<uint64_t>(period_[i]);
    measure_samples_[i] = static_cast<uint64_t>(measure) * static_cast<uint64_t>(period_[i]);
    at += settle_samples_[i] + measure_samples_[i];
  }
  for (int i = 0; i < lines_; ++i) {
    table_offset_[i] = -1;
    if (period_[i] > kMaxTablePeriod) continue;
    table_offset_[i] = static_cast<int64_t>(table_.size());
    for (int64_t m = 0; m < period_[i]; ++m)
      table_.push_back(SineOfLine(plan, i, m, period_[i], cycles_[i]));
  }
  end_k_ = at;
}

double Excitation::Active(uint64_t k) const noexcept {
  if (multisine_) return table_[static_cast<size_t>((k - plan_.start_k) % plan_.period_samples)];
  if (sweep_) {
    // Each sweep starts again at phase 0; the phase is the integral of the instantaneous frequency.
    const double t = static_cast<double>((k - plan_.start_k) % sweep_samples_) / fs_;
    const double f0 = plan_.sweep_start_hz;
    const double phase = plan_.sweep_law == messages::SweepLaw::kLogarithmic
                             ? kTwoPi * f0 * std::expm1(sweep_rate_ * t) / sweep_rate_
                             : kTwoPi * (f0 * t + 0.5 * sweep_rate_ * t * t);
    return plan_.amplitude_m * std::sin(phase);
  }
  // The line holding k (lines are few; a linear scan is cheaper than anything clever).
  int i = lines_ - 1;
  while (i > 0 && k < start_[i]) --i;
  // The phase index in whole samples keeps every period identical to the last bit. (The division
  // is off the loop's critical path; a cursor advanced sample by sample measured slower.)
  const int64_t m = static_cast<int64_t>(k - start_[i]) % period_[i];
  return table_offset_[i] >= 0 ? table_[static_cast<size_t>(table_offset_[i] + m)]
                               : SineOfLine(plan_, i, m, period_[i], cycles_[i]);
}

}  // namespace crest::crone
