#include "plant_emulator/plant_emulator.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "common/errors.hpp"

namespace crest::components {

void PlantEmulator::Configure(runtime::ComponentContext& ctx) {
  const double fs = ctx.run().sample_rate_hz;
  core_ = std::make_unique<components::EmulatorCore>(
      components::LoadEmulatorParams(ctx.params_file()), fs);
  counts_ = ctx.Publish<messages::EncoderCounts>(topics::kEncoderCounts);
  drive_ = ctx.Subscribe<messages::DriveCommand>(topics::kDriveCommand);
  expected_readers_ = ctx.ExpectedReaders(topics::kEncoderCounts);
  expected_writers_ = ctx.ExpectedWriters(topics::kDriveCommand);
  sample_time_ns_ = 1e9 / fs;
  samples_ = ctx.run().samples;
  // At most this many samples in flight (beyond that the stamp ring would wrap; no plant here
  // has a delay anywhere near 512 samples).
  max_ahead_ = std::min<uint64_t>(static_cast<uint64_t>(core_->lookahead()), 512);
  realtime_ = ctx.run().mode == transport::Mode::kRealtime;
  if (realtime_) {
    // A second of periods between two polls (10 ms apart) is plenty.
    periods_ = std::make_unique<runtime::SpscQueue<Period>>(static_cast<size_t>(fs) + 1024);
    arrived_ = std::make_unique<runtime::SpscQueue<messages::DriveCommand>>(4096);
    std::error_code ec;
    std::filesystem::create_directories(ctx.run().run_dir, ec);
    const std::filesystem::path path = ctx.run().run_dir / "emulator_record.csv";
    record_ = std::fopen(path.c_str(), "w");
    if (!record_) throw InvalidSpec(path.string() + ": cannot be created");
    // safe: 1 the actuator's watchdog value, 2 its value at shutdown, 0 a controller command.
    std::fputs("k,late_us,command,command_k,safe\n", record_);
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
    if (d.k != core_->inputs() || d.k >= samples_) {
      out_of_order_.fetch_add(1, std::memory_order_relaxed);  // a command for another sample (or
                                                              // past the run): lockstep is broken
      continue;
    }
    round_trip_.Add(std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::steady_clock::now() - published_at_[d.k & kStampMask])
                        .count());
    core_->PushInput(d.command);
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

void PlantEmulator::Tick(uint64_t, int64_t late_ns) noexcept {
  if (Finished()) return;
  messages::DriveCommand d;
  while (arrived_->Pop(d)) {
    held_ = d;
    have_command_ = true;
  }
  const uint64_t k = core_->k();
  // Over k -> k + 1 the command computed from counts k belongs; an older one held is late.
  if (!have_command_ || held_.k < k) late_.fetch_add(1, std::memory_order_relaxed);
  const double u = have_command_ ? held_.command : 0.0;
  core_->Step(u);
  Period p;
  p.k = k;
  p.late_ns = late_ns;
  p.command = u;
  p.command_k = have_command_ ? static_cast<int64_t>(held_.k) : -1;
  p.flags = have_command_ ? held_.flags : messages::Flags<messages::DriveFlag>();
  if (!periods_->Push(p)) record_dropped_.fetch_add(1, std::memory_order_relaxed);
  ticks_.fetch_add(1, std::memory_order_relaxed);
  PublishCounts();
}

void PlantEmulator::WriteRecord() noexcept {
  if (!periods_) return;
  Period p;
  while (periods_->Pop(p)) {
    std::fprintf(record_, "%llu,%.3f,%.17g,%lld,%d\n", static_cast<unsigned long long>(p.k),
                 static_cast<double>(p.late_ns) / 1e3, p.command,
                 static_cast<long long>(p.command_k),
                 p.flags.has(messages::DriveFlag::kStopSafe)       ? 2
                 : p.flags.has(messages::DriveFlag::kWatchdogSafe) ? 1
                                                                   : 0);
  }
  std::fflush(record_);
}

void PlantEmulator::Poll() { WriteRecord(); }

void PlantEmulator::SafeStop() noexcept {
  WriteRecord();
  if (realtime_) {
    spdlog::info(
        "plant_emulator: {} periods, {} with their drive command late (the latest one held){}",
        ticks_.load(), late_.load(),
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
  c.late = late_.load(std::memory_order_relaxed);
  const auto& s = drive_.stats();
  c.sequence_gaps = s.sequence_gaps + out_of_order_.load(std::memory_order_relaxed);
  c.invalid_dropped = s.invalid_dropped + s.regressions_dropped;
  c.missed_deadlines = s.deadline_missed;
  c.failed_writes = counts_.failed_writes();
  return c;
}

}  // namespace crest::components
