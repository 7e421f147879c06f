#include "actuator_output/actuator_output.hpp"

#include "runtime/device_registry.hpp"

namespace crest::components {
namespace {

// drive_command to the plant emulator over the bus.
class SimActuator : public ActuatorDevice {
 public:
  void Open(runtime::ComponentContext& ctx, const loop::ActuatorParams&) override {
    drive_ = ctx.Publish<messages::DriveCommand>("drive_command");
    expected_readers_ = ctx.ExpectedReaders("drive_command");
  }
  bool Ready() override { return drive_.matched_readers() >= expected_readers_; }
  bool Write(const DriveSample& d) noexcept override {
    messages::DriveCommand m;
    m.k = d.k;
    m.stamp_ns = d.stamp_ns;
    m.command = d.command;
    m.flags = d.flags;
    return drive_.Write(m);
  }

 private:
  runtime::RoutedPublisher<messages::DriveCommand> drive_;
  int expected_readers_ = 0;
};

runtime::DeviceRegistry<ActuatorDevice>& Devices() {
  static runtime::DeviceRegistry<ActuatorDevice> r("actuator device", {{"sim", [] { return std::make_unique<SimActuator>(); }}});
  return r;
}

}  // namespace

std::unique_ptr<ActuatorDevice> CreateActuatorDevice(const std::string& name) { return Devices().Create(name); }
void RegisterActuatorDevice(const std::string& name, ActuatorDeviceFactory factory) {
  Devices().Register(name, std::move(factory));
}
std::vector<std::string> ActuatorDeviceNames() { return Devices().Names(); }

void ActuatorOutput::Configure(runtime::ComponentContext& ctx) {
  const loop::ActuatorParams params = loop::LoadActuatorParams(ctx.params_file());
  core_ = std::make_unique<loop::ActuatorCore>(params, ctx.run().sample_rate_hz);
  try {
    device_ = CreateActuatorDevice(params.device);
  } catch (const InvalidSpec& e) {
    throw InvalidSpec(ctx.params_file().string() + ": device: " + e.what());
  }
  device_->Open(ctx, params);
  effort_ = ctx.Subscribe<messages::ControlEffort>("control_effort");
  expected_writers_ = ctx.ExpectedWriters("control_effort");
  samples_ = ctx.run().samples;
}

bool ActuatorOutput::Ready() { return device_->Ready() && effort_.matched_writers() >= expected_writers_; }

runtime::StepStatus ActuatorOutput::Step() noexcept {
  messages::ControlEffort e;
  runtime::StepStatus status = runtime::StepStatus::kNoInput;
  while (effort_.Take(e) == transport::ReadStatus::kNew) {
    DriveSample d;
    d.k = e.k;
    d.stamp_ns = e.stamp_ns;
    d.command = core_->Command(e.effort, &d.flags);
    if (d.flags & messages::kFlagSaturated) ++saturated_;
    if (!device_->Write(d)) ++refused_;
    done_ = e.k + 1;
    last_stamp_ns_ = e.stamp_ns;
    status = runtime::StepStatus::kOk;
  }
  return status;
}

void ActuatorOutput::SafeStop() noexcept {
  DriveSample d;
  d.k = done_;
  d.stamp_ns = last_stamp_ns_;
  d.command = core_->Safe();
  d.flags = messages::kFlagValid | messages::kFlagWatchdogSafe;
  if (!device_->Write(d)) ++refused_;
}

runtime::Counters ActuatorOutput::counters() const {
  runtime::Counters c = device_ ? device_->counters() : runtime::Counters{};
  c.samples = done_;
  const auto& s = effort_.stats();
  c.sequence_gaps += s.sequence_gaps;
  c.invalid_dropped += s.invalid_dropped + s.regressions_dropped;
  c.missed_deadlines += s.deadline_missed;
  c.failed_writes += refused_;
  return c;
}

}  // namespace crest::components
