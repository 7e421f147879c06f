#pragma once
// plant_emulator: the stage in software. It speaks exactly the hardware side's topics: it
// publishes encoder_counts and takes drive_command. In lockstep it owns the virtual clock: it
// publishes the counts of sample k + 1 only once the drive commands that sample depends on have
// arrived, which with the plant's delay of d whole samples is command k - d (so up to d + 1
// samples are in flight around the loop, and every value is still exactly crest simulate's).
// See README.md.

#include <array>
#include <chrono>

#include "loop/cores.hpp"
#include "runtime/component.hpp"
#include "runtime/latency_histogram.hpp"

namespace crest::components {

class PlantEmulator : public runtime::Component {
 public:
  void Configure(runtime::ComponentContext& ctx) override;
  bool Ready() override;
  void BindTrigger(std::function<void()> step) override { drive_.SetDataCallback(std::move(step)); }
  bool IsClockOwner() const override { return true; }
  void Start() override;
  runtime::StepStatus Step() noexcept override;
  bool Finished() const override { return core_->inputs() >= samples_; }
  runtime::Counters counters() const override;
  void SafeStop() noexcept override;

 private:
  void PublishCounts() noexcept;
  void PublishAhead() noexcept;

  std::unique_ptr<loop::EmulatorCore> core_;
  runtime::RoutedPublisher<messages::EncoderCounts> counts_;
  transport::Subscriber<messages::DriveCommand> drive_;
  int expected_readers_ = 0, expected_writers_ = 0;
  double sample_time_ns_ = 0.0;
  uint64_t samples_ = 0;
  uint64_t max_ahead_ = 0;
  uint64_t out_of_order_ = 0;
  // Lockstep: the wall time from publishing counts k to receiving drive command k (one trip
  // around the loop: encoder, controller, actuator).
  runtime::LatencyHistogram round_trip_;
  static constexpr uint64_t kStampMask = 1023;  // more than any delay in samples (checked at configure)
  std::array<std::chrono::steady_clock::time_point, kStampMask + 1> published_at_{};
};

}  // namespace crest::components
