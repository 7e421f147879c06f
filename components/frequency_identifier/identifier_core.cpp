#include "frequency_identifier/identifier_core.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crone/core/types.hpp"

namespace crest::components {

using crone::kTwoPi;

namespace {

// What every plan kind shares: its id, kind, first sample and amplitude.
messages::ExcitationPlan PlanBase(const IdentifierParams& p, double sample_rate_hz,
                                  uint32_t plan_id, messages::PlanKind kind) {
  messages::ExcitationPlan plan{};
  plan.plan_id = plan_id;
  plan.kind = kind;
  plan.start_k = static_cast<uint64_t>(std::llround(p.start_s * sample_rate_hz));
  plan.amplitude_m = p.amplitude_m;
  return plan;
}

}  // namespace

messages::ExcitationPlan SteppedSinePlan(const IdentifierParams& p, double sample_rate_hz,
                                         uint32_t plan_id) {
  messages::ExcitationPlan plan =
      PlanBase(p, sample_rate_hz, plan_id, messages::PlanKind::kSteppedSine);
  plan.lines = static_cast<uint32_t>(p.frequencies_hz.size());
  plan.settle_cycles = static_cast<uint32_t>(p.settle_cycles);
  plan.measure_cycles = static_cast<uint32_t>(p.measure_cycles);
  // A linear grid (base_hz > 0): segments of one period of the base, line i a whole number of
  // cycles in it, so that its harmonics are lines of the grid too.
  const double base_period =
      p.base_hz > 0.0 ? std::max(2.0, std::round(sample_rate_hz / p.base_hz)) : 0.0;
  plan.period_samples = static_cast<uint64_t>(base_period);
  for (size_t i = 0; i < p.frequencies_hz.size(); ++i) {
    const double period = std::max(2.0, std::round(sample_rate_hz / p.frequencies_hz[i]));
    // Snapped: a whole number of samples per period, or of cycles per base period.
    plan.frequency_hz[i] =
        base_period > 0.0
            ? std::max(1.0, std::round(p.frequencies_hz[i] * base_period / sample_rate_hz)) *
                  sample_rate_hz / base_period
            : sample_rate_hz / period;
    plan.amplitude_scale[i] = p.amplitude_scales.empty() ? 1.0 : p.amplitude_scales[i];
    plan.phase_rad[i] = 0.0;
    // Whole cycles, and at least settle_s / measure_s of time: a fixed number of cycles would leave
    // the high lines milliseconds for the loop's slow transients to die out.
    // (On a linear grid the counts are of base periods.)
    const double f = base_period > 0.0 ? sample_rate_hz / base_period : plan.frequency_hz[i];
    plan.line_settle_cycles[i] =
        static_cast<uint32_t>(std::max<double>(p.settle_cycles, std::ceil(p.settle_s * f - 1e-9)));
    plan.line_measure_cycles[i] = static_cast<uint32_t>(
        std::max<double>(p.measure_cycles, std::ceil(p.measure_s * f - 1e-9)));
  }
  return plan;
}

messages::ExcitationPlan MultisinePlan(const IdentifierParams& p, double sample_rate_hz,
                                       uint32_t plan_id) {
  messages::ExcitationPlan plan =
      PlanBase(p, sample_rate_hz, plan_id, messages::PlanKind::kMultisine);
  const double f_min = *std::min_element(p.frequencies_hz.begin(), p.frequencies_hz.end());
  const int64_t n = std::llround(sample_rate_hz / f_min);
  if (n > (int64_t{1} << 22)) {
    throw InvalidSpec("multisine: " + FormatNumber(f_min) + " Hz needs a period of " +
                      std::to_string(n) + " samples, more than 2^22; raise the lowest frequency");
  }
  std::vector<int64_t> bins;
  for (double f : p.frequencies_hz)
    bins.push_back(std::max<int64_t>(1, std::llround(f * static_cast<double>(n) / sample_rate_hz)));
  std::sort(bins.begin(), bins.end());
  bins.erase(std::unique(bins.begin(), bins.end()), bins.end());
  plan.lines = static_cast<uint32_t>(bins.size());
  plan.period_samples = static_cast<uint64_t>(n);
  plan.periods = static_cast<uint32_t>(p.periods);
  plan.discard_periods = static_cast<uint32_t>(p.discard_periods);
  for (size_t i = 0; i < bins.size(); ++i) {
    plan.frequency_hz[i] = static_cast<double>(bins[i]) * sample_rate_hz / static_cast<double>(n);
    plan.amplitude_scale[i] = 1.0;
    plan.phase_rad[i] = -crone::kPi * static_cast<double>(i) * static_cast<double>(i + 1) /
                        static_cast<double>(bins.size());
  }
  return plan;
}

messages::ExcitationPlan SweepPlan(const IdentifierParams& p, double sample_rate_hz,
                                   uint32_t plan_id) {
  messages::ExcitationPlan plan =
      PlanBase(p, sample_rate_hz, plan_id, messages::PlanKind::kSweptSine);
  plan.lines =
      static_cast<uint32_t>(std::min<size_t>(p.frequencies_hz.size(), messages::kMaxPlanLines));
  // Where to estimate.
  for (size_t i = 0; i < plan.lines; ++i) plan.frequency_hz[i] = p.frequencies_hz[i];
  plan.sweep_start_hz = *std::min_element(p.frequencies_hz.begin(), p.frequencies_hz.end());
  plan.sweep_end_hz = *std::max_element(p.frequencies_hz.begin(), p.frequencies_hz.end());
  plan.sweep_duration_s = p.sweep_s;
  plan.sweep_law = p.sweep_log ? messages::SweepLaw::kLogarithmic : messages::SweepLaw::kLinear;
  plan.periods = static_cast<uint32_t>(p.periods);
  plan.discard_periods = static_cast<uint32_t>(p.discard_periods);
  return plan;
}

messages::ExcitationPlan ExcitationPlanFor(const IdentifierParams& p, double sample_rate_hz,
                                           uint32_t plan_id) {
  if (p.method == "multisine") return MultisinePlan(p, sample_rate_hz, plan_id);
  if (p.method == "sweep") return SweepPlan(p, sample_rate_hz, plan_id);
  return SteppedSinePlan(p, sample_rate_hz, plan_id);
}

}  // namespace crest::components
