#pragma once
// The I/O-free cores of the five components. The components wrap them with bus endpoints;
// crest simulate composes them directly. Same code, same order of operations: a lockstep run of the
// distributed components and crest simulate give bit-identical loop signals. Every Step is
// noexcept and allocation-free after construction.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "loop/trajectory.hpp"

#include "crone/sim/discrete_controller.hpp"
#include "crone/sim/discrete_plant.hpp"
#include "loop/params.hpp"
#include "transport/messages.hpp"

namespace crest::loop {

// One sample of the loop as the controller sees it (the recorded signals).
struct LoopSample {
  uint64_t k = 0;
  double r = 0.0;  // reference, m
  double y = 0.0;  // measured position, m
  double n = 0.0;  // excitation added at the sensor, m
  double e = 0.0;  // r - (y + n), m
  double u = 0.0;  // controller output, input units
  bool reset = false;
};

// The emulator's plant: the model with its delay and every extra resonance in series.
crone::Zpk EmulatedPlant(const EmulatorParams& params);

// The stage: the plant with delay (ZOH), extra resonances, a disturbance force at its input,
// sensor noise and the encoder's quantisation.
class EmulatorCore {
 public:
  EmulatorCore(const EmulatorParams& params, double sample_rate_hz);
  uint64_t k() const { return k_; }
  // The encoder counts at sample k: floor((y_k + noise_k) / resolution), saturated at +-2^62.
  int64_t Counts() const noexcept;
  // The true position y_k (no noise, no quantisation).
  double Position() const noexcept;
  // Applies the drive command u_k (plus the disturbance at k) over one sample; k advances.
  // Same as PushInput(u); Advance().
  void Step(double u) noexcept {
    PushInput(u);
    Advance();
  }
  // The halves of Step for the lockstep emulator, which runs up to the plant's whole-sample delay
  // ahead of the drive commands (see crone::DiscretePlant): the drive command u_j, j = inputs();
  // and the step from k to k + 1, allowed while CanAdvance().
  void PushInput(double u) noexcept;
  bool CanAdvance() const noexcept { return plant_.CanAdvance(); }
  void Advance() noexcept;
  uint64_t inputs() const { return plant_.inputs(); }
  int lookahead() const { return plant_.delay_samples(); }
  const EmulatorParams& params() const { return params_; }

 private:
  EmulatorParams params_;
  double sample_time_s_;
  crone::DiscretePlant plant_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
  double noise_ = 0.0;
  double counts_per_m_;  // 1 / resolution: a multiplication on the loop's critical path, not a division
  uint64_t k_ = 0;
};

// Counts to metres: direction * counts * resolution - offset.
class EncoderCore {
 public:
  explicit EncoderCore(const EncoderParams& params) : params_(params) {}
  double Position(int64_t counts) const noexcept {
    return params_.direction * (static_cast<double>(counts) * params_.resolution_m) - params_.offset_m;
  }

 private:
  EncoderParams params_;
};

// Limits, slew rate and DAC quantisation; the safe value when commands stop.
class ActuatorCore {
 public:
  ActuatorCore(const ActuatorParams& params, double sample_rate_hz);
  // The drive command for u_k; *flags gets kValid, and kSaturated and kSlewLimited as they apply.
  double Command(double u, messages::Flags<messages::DriveFlag>* flags) noexcept;
  // The output when the watchdog has gone off (slew-limited towards the safe value is not used:
  // a stage under a lost controller is driven to the safe value at once).
  double Safe() noexcept;
  const ActuatorParams& params() const { return params_; }

 private:
  double Quantise(double v) const noexcept;
  ActuatorParams params_;
  double max_step_;
  double q_ = 0.0, per_q_ = 0.0;  // DAC step and its inverse (0: no quantisation)
  double last_ = 0.0;
};

// n_k from an excitation plan. Stepped sine (kind 1): line i runs settle + measure whole periods,
// the periods being whole numbers of samples. Multisine (kind 2 is the sweep, 3 the multisine):
// every line at once, line i at bin k_i of a period of period_samples,
//   n_k = amplitude sum_i scale_i sin(2 pi k_i m / N + phase_i),  m = (k - start) mod N,
// for `periods` periods, the first discard_periods of them to settle.
class Excitation {
 public:
  Excitation() = default;
  explicit Excitation(const messages::ExcitationPlan& plan, double sample_rate_hz) { Set(plan, sample_rate_hz); }
  // Throws InvalidSpec for a plan this generator cannot synthesise.
  void Set(const messages::ExcitationPlan& plan, double sample_rate_hz);
  double At(uint64_t k) const noexcept;
  // The first sample after the plan.
  uint64_t end_k() const { return end_k_; }
  // The segment line i is estimated over (stepped: one period of the line; multisine: one period
  // of the multisine), the line's cycles per segment (stepped 1, multisine k_i), the first sample
  // of its measurement and its length (whole segments).
  int64_t period_samples(int line) const { return multisine_ ? plan_.period_samples : period_[line]; }
  int64_t cycles_per_segment(int line) const { return multisine_ ? bins_[line] : cycles_[line]; }
  uint64_t measure_start(int line) const {
    return multisine_ ? plan_.start_k + plan_.discard_periods * plan_.period_samples : start_[line] + settle_samples_[line];
  }
  uint64_t measure_samples(int line) const {
    return multisine_ ? (plan_.periods - plan_.discard_periods) * plan_.period_samples : measure_samples_[line];
  }
  int lines() const { return lines_; }
  bool multisine() const { return multisine_; }
  bool sweep() const { return sweep_; }
  // Sweep: samples per sweep and the first sample measured (after discard_periods sweeps).
  uint64_t sweep_samples() const { return sweep_samples_; }
  uint64_t sweep_measure_start() const { return plan_.start_k + plan_.discard_periods * sweep_samples_; }

  // Lines of up to this many samples per period are read from a table of one period (filled by
  // Set with the very expression At would evaluate: the values are the same to the bit); longer
  // ones call std::sin each sample.
  static constexpr int64_t kMaxTablePeriod = 1 << 16;

 private:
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
  std::array<int64_t, messages::kMaxPlanLines> period_{};  // stepped: samples per segment
  std::array<int64_t, messages::kMaxPlanLines> cycles_{};  // stepped: cycles per segment (1 unless on a linear grid)
  std::array<uint64_t, messages::kMaxPlanLines> start_{}, settle_samples_{}, measure_samples_{};
  uint64_t end_k_ = 0;
};

// The stepped-sine plan of an identifier: frequencies snapped to whole-sample periods (f = fs/P),
// back to back from start_s.
messages::ExcitationPlan SteppedSinePlan(const IdentifierParams& params, double sample_rate_hz, uint32_t plan_id);
// The multisine plan: period N = round(fs / lowest frequency) samples, every frequency snapped to
// its nearest bin k f0 (f0 = fs / N; duplicates merged), Schroeder phases -pi i (i + 1) / lines for
// a low crest factor, `periods` periods of which the first discard_periods settle. Throws
// InvalidSpec when the period would exceed 2^22 samples.
messages::ExcitationPlan MultisinePlan(const IdentifierParams& params, double sample_rate_hz, uint32_t plan_id);
// The swept-sine plan: from the lowest to the highest frequency in sweep_s, logarithmic or linear,
// `periods` sweeps back to back of which the first discard_periods settle.
messages::ExcitationPlan SweepPlan(const IdentifierParams& params, double sample_rate_hz, uint32_t plan_id);
// The plan of params.method.
messages::ExcitationPlan ExcitationPlanFor(const IdentifierParams& params, double sample_rate_hz, uint32_t plan_id);

// r_k from the controller's reference parameters.
class Reference {
 public:
  Reference(const ReferenceParams& params, double sample_rate_hz);
  double At(uint64_t k) const noexcept;
  // The scan's state at time t (zero for the other kinds): for the feedforward.
  MotionState ScanAt(double t_s) const noexcept;

 private:
  ReferenceParams p_;
  double fs_;
  Trajectory scan_;  // kScan
  // A sine whose period is a whole number of samples (up to Excitation::kMaxTablePeriod) comes from one period
  // tabulated at construction, amplitude * sin(2 pi m / period): libm's sin was 5 % of the loop.
  std::vector<double> sine_;
};

// The controller's computation: reference, excitation, error and the CRONE reset controller, with
// live updates applied at a sample boundary.
class ControllerCore {
 public:
  ControllerCore(const ControllerParams& params, double sample_rate_hz);

  LoopSample Step(uint64_t k, double y) noexcept;

  // A new excitation plan, prepared off the real-time path and taken up by the next Step (the plan
  // says from which sample it excites). Throws InvalidSpec for a plan that cannot be synthesised;
  // returns false, changing nothing, while the previous plan has not been taken up yet.
  bool SetExcitation(const messages::ExcitationPlan& plan);

  // Live update, prepared off the real-time path: the controller to switch to at sample apply_k
  // (or at the first sample after it is ready). It must have this one's structure, so that every
  // state carries over. Returns false (and changes nothing) while another update is pending.
  bool Schedule(const crone::DiscreteController& next, uint64_t apply_k);
  // The sample at which the last scheduled update took effect, once it has; each is reported once.
  std::optional<uint64_t> TakeApplied() noexcept;

  const crone::DiscreteController& current() const { return current_data_; }

 private:
  enum Slot : int { kEmpty, kPending, kApplied };
  Reference reference_;
  FeedforwardParams feedforward_;
  bool feedback_ = true;
  double sample_time_s_ = 0.0;
  std::unique_ptr<Excitation> excitation_, next_excitation_;
  std::atomic<bool> excitation_pending_{false};
  std::unique_ptr<crone::DiscreteResetController> active_, next_;
  crone::DiscreteController current_data_, next_data_;
  std::atomic<int> slot_{kEmpty};
  uint64_t apply_k_ = 0, applied_k_ = 0;
};

}  // namespace crest::loop
