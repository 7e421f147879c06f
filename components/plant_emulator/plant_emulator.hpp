#pragma once
// plant_emulator: the stage in software. It speaks exactly the hardware side's topics: it
// publishes encoder_counts and takes drive_command. In lockstep it owns the virtual clock: it
// publishes the counts of sample k + 1 only once the drive commands that sample depends on have
// arrived, which with the plant's delay of d whole samples is command k - d (so up to d + 1
// samples are in flight around the loop, and every value is still exactly crest simulate's).
// With a latency budget of D samples the command computed from sample k drives the stage over
// k + D -> k + D + 1 (lockstep: D leading zeros). In realtime the host's rate loop ticks it once
// per period: StageInput picks the command for the tick by its index (a tick whose command has not
// come holds the value before: a deadline miss; deadline_periods of them in a row, or the
// actuator's safe value, latch the stage's safe drive), it advances the stage one sample and
// publishes the counts; every period is recorded to emulator_record.csv in the run folder (what
// crest simulate --replay reproduces the run from). See README.md.

#include <array>
#include <chrono>

#include "devices/stage_output.hpp"
#include "plant_emulator/emulator_core.hpp"
#include "runtime/component.hpp"
#include "runtime/latency_histogram.hpp"

namespace crest::components {

class PlantEmulator : public runtime::Component {
 public:
  void Configure(runtime::ComponentContext& ctx) override;
  bool Ready() override;
  // Lockstep: stepped by drive commands. Realtime: by the rate loop; drive commands are taken as
  // they arrive (timestamped: the encoder-to-drive latency) and handed to the rate loop.
  void BindTrigger(std::function<void()> step) override {
    if (!realtime_)
      drive_.SetDataCallback(std::move(step));
    else
      drive_.SetDataCallback(step ? std::function<void()>([this] { OnDrive(); })
                                  : std::function<void()>());
  }
  bool IsClockOwner() const override { return true; }
  void Start() override;
  runtime::StepStatus Step() noexcept override;
  bool WantsTicks() const override { return realtime_; }
  runtime::StepStatus Tick(uint64_t period, int64_t late_ns) noexcept override;
  void Poll() override;
  bool Finished() const override {
    return realtime_ ? core_->k() + 1 >= samples_ : commands_.load() >= samples_;
  }
  runtime::Counters counters() const override;
  std::string last_error() const override;
  // The stage record could not be committed whole (SafeStop): the run fails, naming the file.
  bool Failed() const override;
  void SafeStop() noexcept override;

 private:
  void PublishCounts() noexcept;
  void PublishAhead() noexcept;

  void OnDrive() noexcept;

  std::unique_ptr<components::EmulatorCore> core_;
  bool realtime_ = false;
  uint64_t budget_ = 0;  // D, samples
  // Lockstep: the next drive command expected (the commands taken so far).
  std::atomic<uint64_t> commands_{0};
  std::atomic<uint64_t> bounds_dropped_{0};
  // Realtime: what drives the stage at each tick, the record (fed by the middleware's thread).
  std::unique_ptr<StageOutput> stage_;
  // Realtime: counts published -> drive command arrived.
  runtime::LatencyHistogram encoder_to_drive_;
  runtime::RoutedPublisher<messages::EncoderCounts> counts_;
  transport::Subscriber<messages::DriveCommand> drive_;
  int expected_readers_ = 0, expected_writers_ = 0;
  double sample_time_ns_ = 0.0;
  uint64_t samples_ = 0;
  uint64_t max_ahead_ = 0;
  // Written by the drive command's thread, read by counters().
  std::atomic<uint64_t> out_of_order_{0};
  // Lockstep: the wall time from publishing counts k to receiving drive command k (one trip
  // around the loop: encoder, controller, actuator).
  runtime::LatencyHistogram round_trip_;
  // More than any delay in samples (checked at configure)
  static constexpr uint64_t kStampMask = 1023;
  std::array<std::chrono::steady_clock::time_point, kStampMask + 1> published_at_{};
};

}  // namespace crest::components
