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
  deadline_periods_ = ctx.run().deadline_periods;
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
  max_ahead_ = static_cast<uint64_t>(core_->lookahead()) + budget_;
  if (max_ahead_ > 512) {
    throw InvalidSpec(ctx.params_file().string() + ": the plant's delay (" +
                      std::to_string(core_->lookahead()) + " samples) plus the latency budget (" +
                      std::to_string(budget_) + ") exceeds 512 samples in flight");
  }
  if (realtime_) {
    stage_ = std::make_unique<StageInput>(static_cast<int>(budget_), ctx.run().deadline_periods,
                                          params.safe_drive, params.drive_range);
    // A second of periods between two polls (10 ms apart) is plenty.
    periods_ = std::make_unique<runtime::SpscQueue<Period>>(static_cast<size_t>(fs) + 1024);
    arrived_ = std::make_unique<runtime::SpscQueue<messages::DriveCommand>>(4096);
    std::error_code ec;
    std::filesystem::create_directories(ctx.run().run_dir, ec);
    const std::filesystem::path path = ctx.run().run_dir / "emulator_record.csv";
    record_ = std::fopen(path.c_str(), "w");
    if (!record_) throw InvalidSpec(path.string() + ": cannot be created");
    // safe: 1 the actuator's watchdog value, 2 its value at shutdown, 0 a controller command.
    // safe: 1 latched by a watchdog or trip, 2 the stop; miss: 1 the command for this tick
    // (k - D) had not come, the value before was held. What crest simulate --replay reads.
    std::fputs("k,late_us,command,command_k,safe,miss\n", record_);
  } else {
    for (uint64_t i = 0; i < budget_; ++i) core_->PushInput(0.0);  // nothing computed before D
  }
}

PlantEmulator::~PlantEmulator() {
  if (record_) std::fclose(record_);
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
    if (!d.flags.has(messages::DriveFlag::kWatchdogSafe)) encoder_to_drive_.Add(now - d.stamp_ns);
    if (!arrived_->Push(d)) record_dropped_.fetch_add(1, std::memory_order_relaxed);
  }
}

runtime::StepStatus PlantEmulator::Tick(uint64_t, int64_t late_ns) noexcept {
  if (Finished()) return runtime::StepStatus::kDone;
  const uint64_t s = core_->k();
  messages::DriveCommand d;
  while (arrived_->Pop(d)) {
    if (d.flags.has(messages::DriveFlag::kWatchdogSafe)) {
      // The actuator went safe (its watchdog, or its stop): so does the stage, for good.
      const bool stop = d.flags.has(messages::DriveFlag::kStopSafe);
      if (!stage_->latched() && !stop) actuator_safe_at_.store(static_cast<int64_t>(s));
      stage_->Latch(stop ? StageInput::Kind::kStop : StageInput::Kind::kSafe);
      continue;
    }
    stage_->Offer(d.k, d.command, s);
  }
  const StageInput::Choice c = stage_->Select(s);
  core_->Step(c.value);
  Period p;
  p.k = s;
  p.late_ns = late_ns;
  p.command = c.value;
  p.command_k = c.command_k;
  p.kind = c.kind;
  if (!periods_->Push(p)) record_dropped_.fetch_add(1, std::memory_order_relaxed);
  ticks_.fetch_add(1, std::memory_order_relaxed);
  PublishCounts();
  return c.kind == StageInput::Kind::kSafe ? runtime::StepStatus::kFailed
                                           : runtime::StepStatus::kOk;
}

void PlantEmulator::WriteRecord() noexcept {
  if (!periods_) return;
  Period p;
  while (periods_->Pop(p)) {
    using Kind = StageInput::Kind;
    std::fprintf(record_, "%llu,%.3f,%.17g,%lld,%d,%d\n", static_cast<unsigned long long>(p.k),
                 static_cast<double>(p.late_ns) / 1e3, p.command,
                 static_cast<long long>(p.command_k),
                 p.kind == Kind::kStop   ? 2
                 : p.kind == Kind::kSafe ? 1
                                         : 0,
                 p.kind == Kind::kMiss ? 1 : 0);
  }
  std::fflush(record_);
}

void PlantEmulator::Poll() { WriteRecord(); }

void PlantEmulator::SafeStop() noexcept {
  if (realtime_) {
    // The rate loop has stopped: the stage is left at its safe drive, the record's last row.
    stage_->Latch(StageInput::Kind::kStop);
    Period p;
    p.k = core_->k();
    p.command = core_->params().safe_drive;
    p.kind = stage_->latched_kind();
    if (!periods_->Push(p)) record_dropped_.fetch_add(1, std::memory_order_relaxed);
  }
  WriteRecord();
  if (realtime_) {
    const StageInput::Counts n = stage_->counts();
    spdlog::info(
        "plant_emulator: {} periods at a latency budget of {} samples: {} deadline misses (the "
        "value before held), {} commands after their tick, {} beyond the stage clock, {} beyond "
        "the drive range, {} second commands for a sample (none applied){}",
        ticks_.load(), budget_, n.misses, n.late, n.future, n.out_of_range, n.duplicates,
        record_dropped_.load()
            ? ", " + std::to_string(record_dropped_.load()) + " record rows dropped"
            : std::string());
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
  if (stage_) {
    const StageInput::Counts n = stage_->counts();
    c.late = n.misses;
    c.window_dropped += n.future;
    c.bounds_dropped += n.out_of_range;
    c.invalid_dropped += n.duplicates;
    c.trips = stage_->tripped_at() >= 0 || actuator_safe_at_.load() >= 0 ? 1 : 0;
  }
  c.missed_deadlines = s.deadline_missed;
  c.failed_writes = counts_.failed_writes();
  return c;
}

std::string PlantEmulator::last_error() const {
  if (!stage_) return {};
  const double safe = core_->params().safe_drive;
  if (const int64_t at = stage_->tripped_at(); at >= 0) {
    return "stage watchdog: no drive command for its tick " + std::to_string(deadline_periods_) +
           " ticks in a row up to tick " + std::to_string(at) + " (latency budget " +
           std::to_string(budget_) + " samples): the safe drive " + FormatNumber(safe) +
           " is latched until the run ends";
  }
  if (const int64_t at = actuator_safe_at_.load(); at >= 0) {
    return "the actuator sent its safe value at tick " + std::to_string(at) +
           ": the stage's safe drive " + FormatNumber(safe) + " is latched until the run ends";
  }
  return {};
}

}  // namespace crest::components
