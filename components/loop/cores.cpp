#include "loop/cores.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/rounding.hpp"

namespace crest::loop {

using crone::kTwoPi;

crone::Zpk EmulatedPlant(const EmulatorParams& p) {
  crone::Zpk plant = p.plant;
  if (p.mass_scale != 1.0) {
    // gain / (s^2 + c s + k) (monic: the model's mass is 1 in these units) -> gain / (m s^2 + c s + k)
    // = (gain / m) / (s^2 + (c / m) s + k / m), m = mass_scale. The loader checked the form.
    const crone::Complex p1 = plant.poles()[0], p2 = plant.poles()[1];
    const double m = p.mass_scale, half_c = -(p1 + p2).real() / (2.0 * m), k = (p1 * p2).real() / m;
    const double disc = half_c * half_c - k;
    const std::vector<crone::Complex> poles =
        disc >= 0.0 ? std::vector<crone::Complex>{-half_c + std::sqrt(disc), -half_c - std::sqrt(disc)}
                    : std::vector<crone::Complex>{{-half_c, std::sqrt(-disc)}, {-half_c, -std::sqrt(-disc)}};
    plant = crone::Zpk(plant.gain() / m, {}, poles, plant.delay_s());
  }
  if (p.gain_scale != 1.0) plant = crone::Zpk(plant.gain() * p.gain_scale, plant.zeros(), plant.poles(), plant.delay_s());
  for (const Resonance& r : p.resonances) {
    const double w = crone::HzToRadS(r.frequency_hz), z = r.damping;
    const double wd = w * std::sqrt(std::max(0.0, 1.0 - z * z));
    // w^2 / (s^2 + 2 z w s + w^2): unit DC gain.
    plant = plant * crone::Zpk(w * w, {}, {crone::Complex(-z * w, wd), crone::Complex(-z * w, -wd)});
  }
  return plant;
}

EmulatorCore::EmulatorCore(const EmulatorParams& params, double sample_rate_hz)
    : params_(params), sample_time_s_(1.0 / sample_rate_hz),
      plant_(EmulatedPlant(params), 1.0 / sample_rate_hz), rng_(params.seed), normal_(0.0, 1.0),
      counts_per_m_(1.0 / params.encoder_resolution_m) {
  if (params_.sensor_noise_m > 0.0) noise_ = params_.sensor_noise_m * normal_(rng_);
}

double EmulatorCore::Position() const noexcept { return plant_.Output() + params_.initial_position_m; }

int64_t EmulatorCore::Counts() const noexcept {
  return FloorToInt64((Position() + noise_) * counts_per_m_);
}

void EmulatorCore::PushInput(double u) noexcept {
  const Disturbance& d = params_.disturbance;
  const double j = static_cast<double>(plant_.inputs());
  double force = u + d.bias;
  if (d.amplitude != 0.0) force += d.amplitude * std::sin(kTwoPi * d.frequency_hz * sample_time_s_ * j);
  plant_.PushInput(force);
}

void EmulatorCore::Advance() noexcept {
  plant_.Advance();
  ++k_;
  if (params_.sensor_noise_m > 0.0) noise_ = params_.sensor_noise_m * normal_(rng_);
}

ActuatorCore::ActuatorCore(const ActuatorParams& params, double sample_rate_hz)
    : params_(params), max_step_(params.slew_per_s / sample_rate_hz),
      q_(params.dac_bits == 0 ? 0.0 : 2.0 * params.dac_range / std::ldexp(1.0, params.dac_bits)),
      per_q_(q_ == 0.0 ? 0.0 : 1.0 / q_),
      last_(params.safe_value) {}

double ActuatorCore::Quantise(double v) const noexcept {
  if (q_ == 0.0) return v;
  return std::clamp(RoundHalfAway(v * per_q_) * q_, -params_.dac_range, params_.dac_range);
}

double ActuatorCore::Command(double u, messages::Flags<messages::DriveFlag>* flags) noexcept {
  messages::Flags<messages::DriveFlag> f = messages::DriveFlag::kValid;
  double v = u;
  if (v > params_.limit || v < -params_.limit) {
    v = std::clamp(v, -params_.limit, params_.limit);
    f |= messages::DriveFlag::kSaturated;
  }
  if (std::abs(v - last_) > max_step_) {
    v = last_ + std::copysign(max_step_, v - last_);
    f |= messages::DriveFlag::kSlewLimited;
  }
  last_ = v;
  if (flags) *flags = f;
  return Quantise(v);
}

double ActuatorCore::Safe() noexcept {
  last_ = params_.safe_value;
  return Quantise(params_.safe_value);
}

namespace {

// Line `line` at sample m of its segment of `period` samples holding `cycles` of its cycles; the
// phase index is reduced in integers so that every segment is the same to the bit.
double SineOfLine(const messages::ExcitationPlan& plan, int line, int64_t m, int64_t period, int64_t cycles) {
  return plan.amplitude_m * plan.amplitude_scale[line] *
         std::sin(kTwoPi * static_cast<double>((cycles * m) % period) / static_cast<double>(period) + plan.phase_rad[line]);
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
    if (!(f0 > 0.0) || !(f1 > f0) || !(f1 < sample_rate_hz / 2.0) || !(t > 0.0) || plan.periods <= plan.discard_periods) {
      throw InvalidSpec("excitation plan: a sweep needs 0 < start < end < Nyquist, a positive duration and more sweeps than it discards");
    }
    sweep_ = true;
    lines_ = 1;
    fs_ = sample_rate_hz;
    sweep_samples_ = static_cast<uint64_t>(std::llround(t * sample_rate_hz));
    sweep_rate_ = plan.sweep_law == messages::SweepLaw::kLogarithmic ? std::log(f1 / f0) / t : (f1 - f0) / t;
    end_k_ = plan.start_k + static_cast<uint64_t>(plan.periods) * sweep_samples_;
    return;
  }
  if (plan.kind == messages::PlanKind::kMultisine) {
    const int64_t n = static_cast<int64_t>(plan.period_samples);
    if (n < 2 || n > (int64_t{1} << 22) || plan.lines == 0 || plan.periods <= plan.discard_periods) {
      throw InvalidSpec("excitation plan: a multisine needs 2 .. 2^22 samples per period, lines, and more periods than it discards");
    }
    multisine_ = true;
    lines_ = static_cast<int>(plan.lines);
    table_.assign(static_cast<size_t>(n), 0.0);
    for (int i = 0; i < lines_; ++i) {
      const double bins = plan.frequency_hz[i] * static_cast<double>(n) / sample_rate_hz;
      bins_[i] = std::llround(bins);
      if (bins_[i] < 1 || 2 * bins_[i] >= n || std::abs(bins - static_cast<double>(bins_[i])) > 1e-6) {
        throw InvalidSpec("excitation plan line " + std::to_string(i) + ": " + FormatNumber(plan.frequency_hz[i]) +
                          " Hz is not a bin of the multisine period below Nyquist");
      }
      // The phase index in integers (k_i m mod N) keeps every period identical to the last bit.
      for (int64_t m = 0; m < n; ++m) {
        table_[static_cast<size_t>(m)] += plan.amplitude_m * plan.amplitude_scale[i] *
                                          std::sin(kTwoPi * static_cast<double>((bins_[i] * m) % n) / static_cast<double>(n) + plan.phase_rad[i]);
      }
    }
    end_k_ = plan.start_k + static_cast<uint64_t>(plan.periods) * plan.period_samples;
    return;
  }
  if (plan.kind != messages::PlanKind::kSteppedSine) {
    throw InvalidSpec("excitation plan kind " + std::to_string(static_cast<int>(plan.kind)) +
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
      if (cycles_[i] < 1 || 2 * cycles_[i] >= period_[i] || std::abs(cycles - static_cast<double>(cycles_[i])) > 1e-6) {
        throw InvalidSpec("excitation plan line " + std::to_string(i) + ": " + FormatNumber(plan.frequency_hz[i]) +
                          " Hz is not a whole number of cycles in " + std::to_string(period_[i]) + " samples below Nyquist");
      }
    } else {
      const double samples = sample_rate_hz / plan.frequency_hz[i];
      period_[i] = std::llround(samples);
      cycles_[i] = 1;
      if (period_[i] < 2 || std::abs(samples - static_cast<double>(period_[i])) > 1e-9 * samples) {
        throw InvalidSpec("excitation plan line " + std::to_string(i) + ": " + FormatNumber(plan.frequency_hz[i]) +
                          " Hz is not a whole number of samples per period at " + FormatNumber(sample_rate_hz) + " Hz");
      }
    }
    start_[i] = at;
    const uint32_t settle = plan.line_settle_cycles[i] > 0 ? plan.line_settle_cycles[i] : plan.settle_cycles;
    const uint32_t measure = plan.line_measure_cycles[i] > 0 ? plan.line_measure_cycles[i] : plan.measure_cycles;
    settle_samples_[i] = static_cast<uint64_t>(settle) * static_cast<uint64_t>(period_[i]);
    measure_samples_[i] = static_cast<uint64_t>(measure) * static_cast<uint64_t>(period_[i]);
    at += settle_samples_[i] + measure_samples_[i];
  }
  for (int i = 0; i < lines_; ++i) {
    table_offset_[i] = -1;
    if (period_[i] > kMaxTablePeriod) continue;
    table_offset_[i] = static_cast<int64_t>(table_.size());
    for (int64_t m = 0; m < period_[i]; ++m) table_.push_back(SineOfLine(plan, i, m, period_[i], cycles_[i]));
  }
  end_k_ = at;
}

double Excitation::At(uint64_t k) const noexcept {
  if (lines_ == 0 || k < plan_.start_k || k >= end_k_) return 0.0;
  if (multisine_) return table_[static_cast<size_t>((k - plan_.start_k) % plan_.period_samples)];
  if (sweep_) {
    // Each sweep starts again at phase 0; the phase is the integral of the instantaneous frequency.
    const double t = static_cast<double>((k - plan_.start_k) % sweep_samples_) / fs_;
    const double f0 = plan_.sweep_start_hz;
    const double phase = plan_.sweep_law == messages::SweepLaw::kLogarithmic ? kTwoPi * f0 * std::expm1(sweep_rate_ * t) / sweep_rate_
                                              : kTwoPi * (f0 * t + 0.5 * sweep_rate_ * t * t);
    return plan_.amplitude_m * std::sin(phase);
  }
  // The line holding k (lines are few; a linear scan is cheaper than anything clever).
  int i = lines_ - 1;
  while (i > 0 && k < start_[i]) --i;
  // The phase index in whole samples keeps every period identical to the last bit. (The division
  // is off the loop's critical path; a cursor advanced sample by sample measured slower.)
  const int64_t m = static_cast<int64_t>(k - start_[i]) % period_[i];
  return table_offset_[i] >= 0 ? table_[static_cast<size_t>(table_offset_[i] + m)] : SineOfLine(plan_, i, m, period_[i], cycles_[i]);
}

namespace {

// What every plan kind shares: its id, kind, first sample and amplitude.
messages::ExcitationPlan PlanBase(const IdentifierParams& p, double sample_rate_hz, uint32_t plan_id, messages::PlanKind kind) {
  messages::ExcitationPlan plan{};
  plan.plan_id = plan_id;
  plan.kind = kind;
  plan.start_k = static_cast<uint64_t>(std::llround(p.start_s * sample_rate_hz));
  plan.amplitude_m = p.amplitude_m;
  return plan;
}

}  // namespace

messages::ExcitationPlan SteppedSinePlan(const IdentifierParams& p, double sample_rate_hz, uint32_t plan_id) {
  messages::ExcitationPlan plan = PlanBase(p, sample_rate_hz, plan_id, messages::PlanKind::kSteppedSine);
  plan.lines = static_cast<uint32_t>(p.frequencies_hz.size());
  plan.settle_cycles = static_cast<uint32_t>(p.settle_cycles);
  plan.measure_cycles = static_cast<uint32_t>(p.measure_cycles);
  // A linear grid (base_hz > 0): segments of one period of the base, line i a whole number of
  // cycles in it, so that its harmonics are lines of the grid too.
  const double base_period = p.base_hz > 0.0 ? std::max(2.0, std::round(sample_rate_hz / p.base_hz)) : 0.0;
  plan.period_samples = static_cast<uint64_t>(base_period);
  for (size_t i = 0; i < p.frequencies_hz.size(); ++i) {
    const double period = std::max(2.0, std::round(sample_rate_hz / p.frequencies_hz[i]));
    // Snapped: a whole number of samples per period, or of cycles per base period.
    plan.frequency_hz[i] = base_period > 0.0 ? std::max(1.0, std::round(p.frequencies_hz[i] * base_period / sample_rate_hz)) *
                                                   sample_rate_hz / base_period
                                             : sample_rate_hz / period;
    plan.amplitude_scale[i] = 1.0;
    plan.phase_rad[i] = 0.0;
    // Whole cycles, and at least settle_s / measure_s of time: a fixed number of cycles would leave
    // the high lines milliseconds for the loop's slow transients to die out.
    // (On a linear grid the counts are of base periods.)
    const double f = base_period > 0.0 ? sample_rate_hz / base_period : plan.frequency_hz[i];
    plan.line_settle_cycles[i] = static_cast<uint32_t>(std::max<double>(p.settle_cycles, std::ceil(p.settle_s * f - 1e-9)));
    plan.line_measure_cycles[i] = static_cast<uint32_t>(std::max<double>(p.measure_cycles, std::ceil(p.measure_s * f - 1e-9)));
  }
  return plan;
}

messages::ExcitationPlan MultisinePlan(const IdentifierParams& p, double sample_rate_hz, uint32_t plan_id) {
  messages::ExcitationPlan plan = PlanBase(p, sample_rate_hz, plan_id, messages::PlanKind::kMultisine);
  const double f_min = *std::min_element(p.frequencies_hz.begin(), p.frequencies_hz.end());
  const int64_t n = std::llround(sample_rate_hz / f_min);
  if (n > (int64_t{1} << 22)) {
    throw InvalidSpec("multisine: " + FormatNumber(f_min) + " Hz needs a period of " + std::to_string(n) +
                      " samples, more than 2^22; raise the lowest frequency");
  }
  std::vector<int64_t> bins;
  for (double f : p.frequencies_hz) bins.push_back(std::max<int64_t>(1, std::llround(f * static_cast<double>(n) / sample_rate_hz)));
  std::sort(bins.begin(), bins.end());
  bins.erase(std::unique(bins.begin(), bins.end()), bins.end());
  plan.lines = static_cast<uint32_t>(bins.size());
  plan.period_samples = static_cast<uint64_t>(n);
  plan.periods = static_cast<uint32_t>(p.periods);
  plan.discard_periods = static_cast<uint32_t>(p.discard_periods);
  for (size_t i = 0; i < bins.size(); ++i) {
    plan.frequency_hz[i] = static_cast<double>(bins[i]) * sample_rate_hz / static_cast<double>(n);
    plan.amplitude_scale[i] = 1.0;
    plan.phase_rad[i] = -crone::kPi * static_cast<double>(i) * static_cast<double>(i + 1) / static_cast<double>(bins.size());
  }
  return plan;
}

messages::ExcitationPlan SweepPlan(const IdentifierParams& p, double sample_rate_hz, uint32_t plan_id) {
  messages::ExcitationPlan plan = PlanBase(p, sample_rate_hz, plan_id, messages::PlanKind::kSweptSine);
  plan.lines = static_cast<uint32_t>(std::min<size_t>(p.frequencies_hz.size(), messages::kMaxPlanLines));
  for (size_t i = 0; i < plan.lines; ++i) plan.frequency_hz[i] = p.frequencies_hz[i];  // where to estimate
  plan.sweep_start_hz = *std::min_element(p.frequencies_hz.begin(), p.frequencies_hz.end());
  plan.sweep_end_hz = *std::max_element(p.frequencies_hz.begin(), p.frequencies_hz.end());
  plan.sweep_duration_s = p.sweep_s;
  plan.sweep_law = p.sweep_log ? messages::SweepLaw::kLogarithmic : messages::SweepLaw::kLinear;
  plan.periods = static_cast<uint32_t>(p.periods);
  plan.discard_periods = static_cast<uint32_t>(p.discard_periods);
  return plan;
}

messages::ExcitationPlan ExcitationPlanFor(const IdentifierParams& p, double sample_rate_hz, uint32_t plan_id) {
  if (p.method == "multisine") return MultisinePlan(p, sample_rate_hz, plan_id);
  if (p.method == "sweep") return SweepPlan(p, sample_rate_hz, plan_id);
  return SteppedSinePlan(p, sample_rate_hz, plan_id);
}

Reference::Reference(const ReferenceParams& params, double sample_rate_hz) : p_(params), fs_(sample_rate_hz) {
  if (p_.kind == ReferenceKind::kScan) {
    scan_ = Trajectory::TriangularScan(p_.amplitude_m, p_.cycles,
                                       {p_.velocity_m_s, p_.acceleration_m_s2, p_.jerk_m_s3, p_.snap_m_s4}, p_.dwell_s);
    return;
  }
  if (p_.kind != ReferenceKind::kSine || !(p_.frequency_hz > 0.0)) return;
  const double samples = fs_ / p_.frequency_hz;
  const double period = std::round(samples);
  if (period < 2.0 || period > static_cast<double>(Excitation::kMaxTablePeriod) || std::abs(samples - period) > 1e-9 * samples) return;
  sine_.resize(static_cast<size_t>(period));
  for (size_t m = 0; m < sine_.size(); ++m) sine_[m] = p_.amplitude_m * std::sin(kTwoPi * static_cast<double>(m) / period);
}

double Reference::At(uint64_t k) const noexcept {
  const double t = static_cast<double>(k) / fs_;
  if (p_.duration_s > 0.0 && p_.kind != ReferenceKind::kConstant && t >= p_.duration_s) return 0.0;
  switch (p_.kind) {
    case ReferenceKind::kNone: return 0.0;
    case ReferenceKind::kConstant: return p_.position_m;
    case ReferenceKind::kStep: return t >= p_.at_s ? p_.amplitude_m : 0.0;
    case ReferenceKind::kScan: return scan_.At(t).position;
    case ReferenceKind::kSine:
      if (!sine_.empty()) return sine_[static_cast<size_t>(k % sine_.size())];
      return p_.amplitude_m * std::sin(kTwoPi * p_.frequency_hz * t);
  }
  return 0.0;
}

MotionState Reference::ScanAt(double t) const noexcept { return p_.kind == ReferenceKind::kScan ? scan_.At(t) : MotionState{}; }

ControllerCore::ControllerCore(const ControllerParams& params, double sample_rate_hz)
    : reference_(params.reference, sample_rate_hz), feedforward_(params.feedforward), feedback_(params.feedback),
      sample_time_s_(1.0 / sample_rate_hz),
      active_(std::make_unique<crone::DiscreteResetController>(params.controller.controller)),
      next_(std::make_unique<crone::DiscreteResetController>(params.controller.controller)),
      current_data_(params.controller.controller) {
  excitation_ = std::make_unique<Excitation>();
  next_excitation_ = std::make_unique<Excitation>();
}

bool ControllerCore::SetExcitation(const messages::ExcitationPlan& plan) {
  if (excitation_pending_.load(std::memory_order_acquire)) return false;
  // next_excitation_ is idle while nothing is pending: prepare it here, off the real-time path.
  next_excitation_->Set(plan, current_data_.sample_rate_hz);
  excitation_pending_.store(true, std::memory_order_release);
  return true;
}

LoopSample ControllerCore::Step(uint64_t k, double y) noexcept {
  if (slot_.load(std::memory_order_acquire) == kPending && k >= apply_k_) {
    next_->CopyStateFrom(*active_);
    active_.swap(next_);
    applied_k_ = k;
    slot_.store(kApplied, std::memory_order_release);
  }
  if (excitation_pending_.load(std::memory_order_acquire)) {
    excitation_.swap(next_excitation_);
    excitation_pending_.store(false, std::memory_order_release);
  }
  LoopSample s;
  s.k = k;
  s.r = reference_.At(k);
  s.y = y;
  s.n = excitation_->At(k);
  s.e = s.r - (s.y + s.n);
  s.u = feedback_ ? active_->Step(s.e) : 0.0;
  s.reset = feedback_ && active_->reset_fired();
  if (feedforward_.enabled) {
    // The held u_k acts over [kT, (k+1)T) after the delay: the scan at the middle of that interval.
    const MotionState r = reference_.ScanAt(static_cast<double>(k) * sample_time_s_ + feedforward_.advance_s + 0.5 * sample_time_s_);
    s.u += (feedforward_.mass * r.acceleration + feedforward_.damping * r.velocity + feedforward_.stiffness * r.position) /
           feedforward_.gain;
  }
  return s;
}

bool ControllerCore::Schedule(const crone::DiscreteController& next, uint64_t apply_k) {
  if (slot_.load(std::memory_order_acquire) != kEmpty) return false;
  // next_ is idle while the slot is empty: configure it here, off the real-time path.
  next_->Configure(next);
  if (!next_->SameStructure(*active_)) {
    next_->Configure(current_data_);
    throw InvalidSpec("the new controller has a different structure (sections or reset states) "
                      "than the running one; it cannot take over its states");
  }
  next_data_ = next;
  apply_k_ = apply_k;
  slot_.store(kPending, std::memory_order_release);
  return true;
}

std::optional<uint64_t> ControllerCore::TakeApplied() noexcept {
  if (slot_.load(std::memory_order_acquire) != kApplied) return std::nullopt;
  std::swap(current_data_, next_data_);
  const uint64_t k = applied_k_;
  slot_.store(kEmpty, std::memory_order_release);
  return k;
}

}  // namespace crest::loop
