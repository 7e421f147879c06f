#pragma once
// actuator_output: the controller's effort to the drive command: saturation, slew rate, DAC
// quantisation, and the safe value when the process stops (and, in realtime, when commands stop).
// Device sim sends drive_command to the plant emulator; a hardware driver replaces it (see
// README.md for the interface).

#include "actuator_output/actuator_device.hpp"
#include "loop/cores.hpp"
#include "runtime/component.hpp"

namespace crest::components {

class ActuatorOutput : public runtime::Component {
 public:
  void Configure(runtime::ComponentContext& ctx) override;
  bool Ready() override;
  void BindTrigger(std::function<void()> step) override { effort_.SetDataCallback(std::move(step)); }
  runtime::StepStatus Step() noexcept override;
  void SafeStop() noexcept override;
  bool Finished() const override { return samples_ > 0 && done_ >= samples_; }
  runtime::Counters counters() const override;

 private:
  std::unique_ptr<loop::ActuatorCore> core_;
  std::unique_ptr<ActuatorDevice> device_;
  transport::Subscriber<messages::ControlEffort> effort_;
  int expected_writers_ = 0;
  uint64_t samples_ = 0, done_ = 0;
  int64_t last_stamp_ns_ = 0;
  uint64_t saturated_ = 0, refused_ = 0;
};

}  // namespace crest::components
