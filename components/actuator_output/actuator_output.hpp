#pragma once
// actuator_output: the controller's effort to the drive command: saturation, slew rate, DAC
// quantisation, and the safe value when the process stops (and, in realtime, when commands stop).
// Device sim sends drive_command to the plant emulator; a hardware driver replaces it (see
// README.md for the interface). A DAC on the stage's sample clock (ActuatorDevice::Clocked) gets
// each command at its tick k + D (StageOutput: misses held and counted, deadline_periods of them in
// a row latch the safe value; every tick in dac_record.csv, which crest simulate --replay reads).

#include <algorithm>
#include <atomic>
#include <string>

#include "actuator_output/actuator_core.hpp"
#include "devices/actuator_device.hpp"
#include "devices/stage_output.hpp"
#include "runtime/component.hpp"

namespace crest::components {

class ActuatorOutput : public runtime::Component {
 public:
  void Configure(runtime::ComponentContext& ctx) override;
  bool Ready() override;
  void BindTrigger(std::function<void()> step) override {
    effort_.SetDataCallback(std::move(step));
  }
  runtime::StepStatus Step() noexcept override;
  // Realtime watchdog: once commands have started, watchdog_periods periods without one drive the
  // safe value (flagged DriveFlag::kWatchdogSafe), and it is latched: a command that comes later is
  // not applied, the component fails (the process exits 1) and last_error names the trip.
  bool WantsTicks() const override { return realtime_; }
  runtime::StepStatus Tick(uint64_t period, int64_t late_ns) noexcept override;
  // The watchdog's resolution: 1 ms (or the sample period, if longer).
  double TickRateHz(double sample_rate_hz) const override {
    return std::min(sample_rate_hz, 1000.0);
  }
  void Poll() override;
  void SafeStop() noexcept override;
  bool Finished() const override { return samples_ > 0 && done_.load() >= samples_; }
  runtime::Counters counters() const override;
  std::string last_error() const override;
  // A clocked DAC's record that could not be written whole (a full disk): the run fails.
  bool Failed() const override;

 private:
  void WriteSafe() noexcept;
  // A clocked device's tick s (its clock's thread).
  DriveSample ClockTick(uint64_t s, int64_t late_ns) noexcept;

  std::unique_ptr<components::ActuatorCore> core_;
  bool realtime_ = false;
  int64_t watchdog_ns_ = 0;
  std::atomic<int64_t> last_command_ns_{0};  // steady clock; 0: no command yet
  std::atomic<bool> writing_{false};  // Step is writing a command (against the watchdog's trip)
  std::atomic<bool> tripped_{false};  // latched until the run ends
  std::atomic<uint64_t> tripped_at_k_{0};  // the samples applied when it tripped
  std::atomic<uint64_t> after_trip_{0};    // commands that came after the trip, not applied
  std::atomic<uint64_t> trips_{0};
  std::atomic<bool> saturation_trip_{false};       // the trip was the supervisor's (saturated run)
  std::atomic<bool> saturation_by_window_{false};  // the trip was the window's, not in a row
  SaturationSupervisor supervisor_{0};             // made at Configure; Step only
  uint64_t trips_logged_ = 0;
  // A clocked device's ticks (destroyed after the device, which stops calling ClockTick).
  std::unique_ptr<StageOutput> stage_;
  std::unique_ptr<ActuatorDevice> device_;
  transport::Subscriber<messages::ControlEffort> effort_;
  int expected_writers_ = 0;
  uint64_t samples_ = 0;
  std::atomic<uint64_t> done_{0};
  std::atomic<int64_t> last_stamp_ns_{0};  // read by the watchdog's tick as well
  uint64_t saturated_ = 0;
  std::atomic<uint64_t> refused_{0};
};

}  // namespace crest::components
