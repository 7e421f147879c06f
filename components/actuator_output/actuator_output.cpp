#include "actuator_output/actuator_output.hpp"

namespace crest::components {

void ActuatorOutput::Configure(runtime::ComponentContext& ctx) {
  core_ = std::make_unique<loop::ActuatorCore>(loop::LoadActuatorParams(ctx.params_file()), ctx.run().sample_rate_hz);
  effort_ = ctx.Subscribe<messages::ControlEffort>("control_effort");
  drive_ = ctx.Publish<messages::DriveCommand>("drive_command");
  expected_readers_ = ctx.ExpectedReaders("drive_command");
  expected_writers_ = ctx.ExpectedWriters("control_effort");
  samples_ = ctx.run().samples;
}

bool ActuatorOutput::Ready() {
  return drive_.matched_readers() >= expected_readers_ && effort_.matched_writers() >= expected_writers_;
}

runtime::StepStatus ActuatorOutput::Step() noexcept {
  messages::ControlEffort e;
  runtime::StepStatus status = runtime::StepStatus::kNoInput;
  while (effort_.Take(e) == transport::ReadStatus::kNew) {
    messages::DriveCommand d;
    d.k = e.k;
    d.stamp_ns = e.stamp_ns;
    d.command = core_->Command(e.effort, &d.flags);
    if (d.flags & messages::kFlagSaturated) ++saturated_;
    drive_.Write(d);
    done_ = e.k + 1;
    last_stamp_ns_ = e.stamp_ns;
    status = runtime::StepStatus::kOk;
  }
  return status;
}

void ActuatorOutput::SafeStop() noexcept {
  messages::DriveCommand d;
  d.k = done_;
  d.stamp_ns = last_stamp_ns_;
  d.command = core_->Safe();
  d.flags = messages::kFlagValid | messages::kFlagWatchdogSafe;
  drive_.Write(d);
}

runtime::Counters ActuatorOutput::counters() const {
  runtime::Counters c;
  c.samples = done_;
  const auto& s = effort_.stats();
  c.sequence_gaps = s.sequence_gaps;
  c.invalid_dropped = s.invalid_dropped + s.regressions_dropped;
  c.missed_deadlines = s.deadline_missed;
  c.failed_writes = drive_.failed_writes();
  return c;
}

}  // namespace crest::components
