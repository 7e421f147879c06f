#include "plant_emulator/plant_emulator.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "common/errors.hpp"
#include "common/format.hpp"

namespace crest::components {

void PlantEmulator::Configure(runtime::ComponentContext& ctx) {
  const double fs = ctx.run().sample_rate_hz;
  realtime_ = ctx.run().mode == transport::Mode::kRealtime;
  budget_ = static_cast<uint64_t>(ctx.run().latency_budget_samples);
  const EmulatorParams params = components::LoadEmulatorParams(ctx.params_file());
  // Lockstep runs the plant up to its delay plus D ahead of the commands (D leading zeros below).
  core_ = std::make_unique<components::EmulatorCore>(params, fs,
                                                     realtime_ ? 0 : static_cast<int>(budget_));
  counts_ = ctx.Publish<messages::EncoderCounts>(topics::kEncoderCounts);
  drive_ = ctx.Subscribe<messages::DriveCommand>(topics::kDriveCommand);
  // The stage places each command by its own clock (lockstep: exactly the next one; realtime:
  // StageInput's window), so no index from the wire can block later commands.
  drive_.SetIndexOrdering(false);
  drive_.SetIndexEnd(transport::kProbeIndex);
  expected_readers_ = ctx.ExpectedReaders(topics::kEncoderCounts);
  expected_writers_ = ctx.ExpectedWriters(topics::kDriveCommand);
  sample_time_ns_ = 1e9 / fs;
  samples_ = ctx.run().samples;
  // At most this many samples in flight (beyond that the stamp ring would wrap).
  max_ahead_ = static_cast<uint64_t>(core_->lockstep_ahead(static_cast<int>(budget_)));
  if (max_ahead_ > 512) {
    throw InvalidSpec(ctx.params_file().string() + ": the plant's delay (" +
                      std::to_string(core_->lookahead()) + " samples) plus the latency budget (" +
                      std::to_string(budget_) + ") exceeds 512 samples in flight");
  }
  if (realtime_) {
    stage_ = std::make_unique<StageOutput>(ctx.run(), params.safe_drive, params.drive_range,
                                           ctx.run().run_dir / "emulator_record.csv");
  } else {
    for (uint64_t i = 0; i < budget_; ++i) core_->PushInput(0.0);  // nothing computed before D
  }
}

bool PlantEmulator::Ready() {
  return counts_.matched_readers() >= expected_readers_ &&
         drive_.matched_writers() >= expected_writers_;
}

void PlantEmulator::PublishCounts() noexcept {
  messages::EncoderCounts m;
  m.k = core_->k();
  // Lockstep: virtual time. Realtime: the steady clock, which every process of a host shares (the
  // stamp travels with the sample to the drive command: the loop's latency).
  m.stamp_ns = realtime_ ? std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::steady_clock::now().time_since_epoch())
                               .count()
                         : static_cast<int64_t>(static_cast<double>(m.k) * sample_time_ns_);
  m.counts = core_->Counts();
  // A diverged emulator (NaN or an overflowing position) sends saturated counts marked invalid.
  const double y = core_->Position();
  m.flags = std::abs(y / core_->params().encoder_resolution_m) < 4.6e18
                ? messages::Flags<messages::EncoderFlag>(messages::EncoderFlag::kValid)
                : messages::Flags<messages::EncoderFlag>();
  published_at_[m.k & kStampMask] = std::chrono::steady_clock::now();
  counts_.Write(m);
}

void PlantEmulator::PublishAhead() noexcept {
  // Counts k + 1 need drive commands up to k - d only: publish as far as the delay allows.
  while (core_->k() + 1 < samples_ && core_->CanAdvance() &&
         core_->k() < core_->inputs() + max_ahead_) {
    core_->Advance();
    PublishCounts();
  }
}

void PlantEmulator::Start() {
  // Sample 0 only. Start runs on the host thread while Step runs on the middleware's, as soon as
  // the first drive command is back: publishing further ahead here would race Step for the plant
  // state (seen under load as counts out of order on the wire). The first Step fills the pipeline.
  PublishCounts();
}

runtime::StepStatus PlantEmulator::Step() noexcept {
  messages::DriveCommand d;
  runtime::StepStatus status = runtime::StepStatus::kNoInput;
  while (drive_.Take(d) == transport::ReadStatus::kNew) {
    // The actuator's safe value at shutdown comes after the last sample of a lockstep run:
    // nothing is left to apply it to.
    if (d.flags.has(messages::DriveFlag::kWatchdogSafe)) continue;
    if (d.k != commands_ || d.k >= samples_) {
      out_of_order_.fetch_add(1, std::memory_order_relaxed);  // a command for another sample (or
                                                              // past the run): lockstep is broken
      continue;
    }
    if (!(std::abs(d.command) <= core_->params().drive_range)) {
      bounds_dropped_.fetch_add(1, std::memory_order_relaxed);  // not a command for this stage
      continue;
    }
    round_trip_.Add(std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::steady_clock::now() - published_at_[d.k & kStampMask])
                        .count());
    commands_.store(d.k + 1, std::memory_order_relaxed);
    // Command k drives the stage over k + D -> k + D + 1: the last D commands act past the run.
    if (d.k + budget_ < samples_) core_->PushInput(d.command);
    PublishAhead();
    status = runtime::StepStatus::kOk;
  }
  return Finished() ? runtime::StepStatus::kDone : status;
}

void PlantEmulator::OnDrive() noexcept {
  messages::DriveCommand d;
  while (drive_.Take(d) == transport::ReadStatus::kNew) {
    const int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::steady_clock::now().time_since_epoch())
                            .count();
    if (!d.flags.has(messages::DriveFlag::kWatchdogSafe)) {
      encoder_to_drive_.Add(now - d.stamp_ns);
      stage_->Arrive(d.k, d.command);
    } else {  // the actuator went safe (its watchdog, or its stop): so does the stage, for good
      stage_->ArriveSafe(d.flags.has(messages::DriveFlag::kStopSafe));
    }
  }
}

runtime::StepStatus PlantEmulator::Tick(uint64_t, int64_t late_ns) noexcept {
  if (Finished()) return runtime::StepStatus::kDone;
  const StageInput::Choice c = stage_->Tick(core_->k(), late_ns);
  core_->Step(c.value);
  PublishCounts();
  return c.kind == StageInput::Kind::kSafe ? runtime::StepStatus::kFailed
                                           : runtime::StepStatus::kOk;
}

void PlantEmulator::Poll() {
  if (stage_) stage_->Flush();
}

void PlantEmulator::SafeStop() noexcept {
  if (realtime_) {
    // The rate loop has stopped: the stage is left at its safe drive, the record's last row.
    stage_->Stop(core_->k());
    // Renamed from .partial only when whole: every tick's row written (a full disk fails the run).
    if (const std::string error = stage_->Commit(); !error.empty())
      spdlog::error("plant_emulator: {}", error);
    spdlog::info("plant_emulator: {}", stage_->Summary());
    spdlog::info(
        "plant_emulator: encoder-to-drive latency (counts published -> drive command here) {}",
        encoder_to_drive_.Summary());
  }
  if (round_trip_.count() > 0)
    spdlog::info("plant_emulator: loop round trip {}", round_trip_.Summary());
}

runtime::Counters PlantEmulator::counters() const {
  runtime::Counters c;
  c.samples = core_ ? core_->k() : 0;
  const auto& s = drive_.stats();
  c.sequence_gaps = s.sequence_gaps + out_of_order_.load(std::memory_order_relaxed);
  c.invalid_dropped = s.invalid_dropped + s.regressions_dropped;
  c.window_dropped += s.window_dropped;
  c.invalid_dropped += s.foreign_dropped;  // not the deployment's writers
  c.bounds_dropped = bounds_dropped_.load(std::memory_order_relaxed);
  if (stage_) stage_->AddTo(c);
  c.missed_deadlines = s.deadline_missed;
  c.failed_writes = counts_.failed_writes();
  return c;
}

bool PlantEmulator::Failed() const { return stage_ && !stage_->commit_error().empty(); }

std::string PlantEmulator::last_error() const {
  if (!stage_) return "";
  return stage_->commit_error().empty() ? stage_->last_error("stage") : stage_->commit_error();
}

}  // namespace crest::components
