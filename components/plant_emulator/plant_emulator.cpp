#include "plant_emulator/plant_emulator.hpp"

namespace crest::components {

void PlantEmulator::Configure(runtime::ComponentContext& ctx) {
  const double fs = ctx.run().sample_rate_hz;
  core_ = std::make_unique<loop::EmulatorCore>(loop::LoadEmulatorParams(ctx.params_file()), fs);
  counts_ = ctx.Publish<messages::EncoderCounts>("encoder_counts");
  drive_ = ctx.Subscribe<messages::DriveCommand>("drive_command");
  expected_readers_ = ctx.ExpectedReaders("encoder_counts");
  expected_writers_ = ctx.ExpectedWriters("drive_command");
  sample_time_ns_ = 1e9 / fs;
  samples_ = ctx.run().samples;
}

bool PlantEmulator::Ready() {
  return counts_.matched_readers() >= expected_readers_ && drive_.matched_writers() >= expected_writers_;
}

void PlantEmulator::PublishCounts() noexcept {
  messages::EncoderCounts m;
  m.k = core_->k();
  m.stamp_ns = static_cast<int64_t>(static_cast<double>(m.k) * sample_time_ns_);  // virtual time
  m.counts = core_->Counts();
  m.flags = messages::kFlagValid;
  counts_.Write(m);
}

void PlantEmulator::Start() { PublishCounts(); }

runtime::StepStatus PlantEmulator::Step() noexcept {
  messages::DriveCommand d;
  runtime::StepStatus status = runtime::StepStatus::kNoInput;
  while (drive_.Take(d) == transport::ReadStatus::kNew) {
    if (d.k != core_->k()) {
      ++out_of_order_;  // a command for another sample: lockstep is broken
      continue;
    }
    core_->Step(d.command);
    status = runtime::StepStatus::kOk;
    if (core_->k() < samples_) PublishCounts();
  }
  return Finished() ? runtime::StepStatus::kDone : status;
}

runtime::Counters PlantEmulator::counters() const {
  runtime::Counters c;
  c.samples = core_ ? core_->k() : 0;
  const auto& s = drive_.stats();
  c.sequence_gaps = s.sequence_gaps + out_of_order_;
  c.invalid_dropped = s.invalid_dropped + s.regressions_dropped;
  c.missed_deadlines = s.deadline_missed;
  return c;
}

}  // namespace crest::components
