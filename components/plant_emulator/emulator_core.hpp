#pragma once
// The plant emulator's I/O-free core: the stage the component (and crest simulate) advances. Step
// is noexcept and allocation-free after construction.

#include <array>
#include <atomic>
#include <cstdint>
#include <random>

#include "crone/sim/discrete_plant.hpp"
#include "plant_emulator/emulator_params.hpp"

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

// What drives the stage at each tick under a latency budget of D samples (logical execution time):
// at tick s (the stage advancing s -> s + 1) the command computed from sample s - D, when it came
// in time; before tick D nothing was computed yet (0); a tick whose command has not come holds
// the value of the tick before (a DAC holds) and is a deadline miss; deadline_periods misses in a
// row trip the stage's own watchdog, and from a trip (or the actuator's safe value, or a stop) on
// the stage gets its safe drive until the run ends. The plant emulator's rate loop and crest
// simulate (which replays a realtime run's misses with it) both decide with this one class.
// Offer and Select are noexcept and allocation-free; one thread calls them, counters() any.
class StageInput {
 public:
  enum class Kind : uint8_t {
    kOnTime,       // the command for this tick
    kBeforeFirst,  // s < D: no command can exist yet
    kMiss,         // its command had not come: the previous value held
    kSafe,         // latched: a watchdog (the stage's or the actuator's) or a supervisor trip
    kStop,         // latched: the run is stopping
  };
  enum class Offered : uint8_t {
    kAccepted,
    kLate,        // its tick has passed (k < s - D): never applied
    kFuture,      // beyond the stage clock (k > s): no such sample was measured yet
    kOutOfRange,  // |command| beyond the stage's drive range (or not finite)
    kDuplicate,   // a command for this sample was accepted already (a second writer)
  };
  struct Choice {
    double value = 0.0;
    Kind kind = Kind::kBeforeFirst;
    int64_t command_k = -1;  // the sample the applied value was computed from (-1: none)
  };
  struct Counts {
    uint64_t misses = 0, late = 0, future = 0, out_of_range = 0, duplicates = 0;
  };

  StageInput(int budget_samples, int deadline_periods, double safe_drive, double drive_range);
  // A drive command for sample k, offered while the stage is at tick s (before Select(s)).
  Offered Offer(uint64_t k, double command, uint64_t s) noexcept;
  // The value for tick s; called once per tick, s increasing by one.
  Choice Select(uint64_t s) noexcept;
  // From the next Select on, the safe drive (kSafe or kStop), until the run ends.
  void Latch(Kind why) noexcept;
  bool latched() const noexcept { return latched_ != Kind::kOnTime; }
  Kind latched_kind() const noexcept { return latched_; }
  // The tick of the trip by the stage's own watchdog (deadline_periods misses in a row), or -1.
  int64_t tripped_at() const noexcept { return tripped_at_.load(std::memory_order_relaxed); }
  Counts counts() const noexcept;

 private:
  static constexpr uint64_t kRing = 512;  // > kMaxLatencyBudgetSamples + 1 slots in use
  struct Slot {
    uint64_t k = UINT64_MAX;
    double command = 0.0;
  };
  static void Bump(std::atomic<uint64_t>& c) noexcept {
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  int budget_, deadline_periods_;
  double safe_drive_, drive_range_;
  std::array<Slot, kRing> ring_{};
  double held_ = 0.0;
  int64_t held_k_ = -1;
  int in_a_row_ = 0;
  Kind latched_ = Kind::kOnTime;  // kOnTime: not latched
  std::atomic<int64_t> tripped_at_{-1};
  std::atomic<uint64_t> misses_{0}, late_{0}, future_{0}, out_of_range_{0}, duplicates_{0};
};

}  // namespace crest::components
