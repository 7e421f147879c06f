#pragma once
// The plant emulator's I/O-free core: the stage the component (and crest simulate) advances. Step
// is noexcept and allocation-free after construction.

#include <array>
#include <atomic>
#include <cstdint>
#include <random>

#include "crone/sim/discrete_plant.hpp"
#include "plant_emulator/emulator_params.hpp"
#include "stage/stage_input.hpp"

namespace crest::components {

// The emulator's plant: the model with its delay and every extra resonance in series.
crone::Zpk EmulatedPlant(const EmulatorParams& params);

// The stage: the plant with delay (ZOH), extra resonances, a disturbance force at its input,
// sensor noise and the encoder's quantisation.
class EmulatorCore {
 public:
  // input_lead: inputs that may be pushed ahead of the state (the lockstep emulator's D zeros).
  EmulatorCore(const EmulatorParams& params, double sample_rate_hz, int input_lead = 0);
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
  // Lockstep: how far the counts may run ahead of the last command back, the plant's delay plus
  // the latency budget (PlantEmulator publishes that far; crest bench lockstep's floor keeps as
  // many in flight, plus the sample being answered).
  int lockstep_ahead(int latency_budget_samples) const {
    return lookahead() + latency_budget_samples;
  }
  const EmulatorParams& params() const { return params_; }

 private:
  EmulatorParams params_;
  double sample_time_s_;
  crone::DiscretePlant plant_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
  double noise_ = 0.0;
  double counts_per_m_;  // 1 / resolution: a multiplication on the loop's critical path, not a
                         // division
  uint64_t k_ = 0;
};

}  // namespace crest::components
