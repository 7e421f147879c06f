#include "actuator_output/actuator_output.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "common/format.hpp"

namespace crest::components {
void ActuatorOutput::Configure(runtime::ComponentContext& ctx) {
  const components::ActuatorParams params = components::LoadActuatorParams(ctx.params_file());
  core_ = std::make_unique<components::ActuatorCore>(params, ctx.run().sample_rate_hz);
  realtime_ = ctx.run().mode == transport::Mode::kRealtime;
  device_ = CreateActuatorDevice(params, ctx.params_file());
  device_->Open(ctx, params);
  CheckClockedMode(*device_, params, realtime_, ctx.params_file());
  if (device_->Clocked()) {
    // The commands are limited to +-limit already: beyond it is only what is not a number.
    stage_ = std::make_unique<StageOutput>(ctx.run(), params.safe_value, params.limit,
                                           ctx.run().run_dir / "dac_record.csv");
    device_->BindClock(
        [this](uint64_t s, int64_t late_ns) noexcept { return ClockTick(s, late_ns); });
  }
  effort_ = ctx.Subscribe<messages::ControlEffort>(topics::kControlEffort);
  expected_writers_ = ctx.ExpectedWriters(topics::kControlEffort);
  samples_ = ctx.run().samples;
  watchdog_ns_ = std::llround(1e9 * params.watchdog_periods / ctx.run().sample_rate_hz);
  supervisor_ = SaturationSupervisor(params.saturation_trip_periods);
}

namespace {
int64_t SteadyNs() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

void ActuatorOutput::WriteSafe() noexcept {
  if (stage_) {  // from the clock's next tick on
    if (!stage_->ArriveSafe(false)) ++refused_;
    return;
  }
  DriveSample d;
  d.k = done_.load();
  d.stamp_ns = last_stamp_ns_.load(std::memory_order_relaxed);
  // The safe value as it is (no slew, no state touched): this may run beside Step.
  d.command = core_->params().safe_value;
  d.flags = messages::DriveFlag::kValid | messages::DriveFlag::kWatchdogSafe;
  if (!device_->Write(d)) ++refused_;
}

DriveSample ActuatorOutput::ClockTick(uint64_t s, int64_t late_ns) noexcept {
  const StageInput::Choice c = stage_->Tick(s, late_ns);
  DriveSample d;
  d.k = s;
  d.command = c.value;
  d.flags = messages::DriveFlag::kValid;
  if (c.kind == StageInput::Kind::kSafe) d.flags = d.flags | messages::DriveFlag::kWatchdogSafe;
  if (c.kind == StageInput::Kind::kStop)
    d.flags = d.flags | messages::DriveFlag::kWatchdogSafe | messages::DriveFlag::kStopSafe;
  return d;
}

runtime::StepStatus ActuatorOutput::Tick(uint64_t, int64_t) noexcept {
  if (tripped_.load(std::memory_order_relaxed) || (stage_ && stage_->tripped()))
    return runtime::StepStatus::kFailed;
  const int64_t last = last_command_ns_.load(std::memory_order_acquire);
  // Not before the first command, not after the last sample of the run, once per silence.
  if (last == 0 || Finished() || SteadyNs() - last <= watchdog_ns_) return runtime::StepStatus::kOk;
  // Trip first, then let a command write already under way finish (Step announces each write
  // before it checks the trip, both sequentially consistent): the safe value is written last.
  tripped_at_k_.store(done_.load(), std::memory_order_relaxed);
  tripped_.store(true, std::memory_order_seq_cst);
  while (writing_.load(std::memory_order_seq_cst)) {
  }
  trips_.fetch_add(1, std::memory_order_relaxed);
  WriteSafe();
  return runtime::StepStatus::kFailed;  // the loop is broken: the run ends, failed
}

void ActuatorOutput::Poll() {
  if (stage_) stage_->Flush();
  const uint64_t trips = trips_.load();
  if (trips != trips_logged_) {
    spdlog::warn(
        "actuator_output: watchdog: no command for {} ms, drive at the safe value {} (trip {})",
        static_cast<double>(watchdog_ns_) / 1e6, core_->params().safe_value, trips);
    trips_logged_ = trips;
  }
}

bool ActuatorOutput::Ready() {
  return device_->Ready() && effort_.matched_writers() >= expected_writers_;
}

runtime::StepStatus ActuatorOutput::Step() noexcept {
  messages::ControlEffort e;
  runtime::StepStatus status = runtime::StepStatus::kNoInput;
  while (effort_.Take(e) == transport::ReadStatus::kNew) {
    // No lock: the write is announced before the trip is checked, and the watchdog's Tick trips
    // before it waits for an announced write, so no command lands after the safe value.
    writing_.store(true, std::memory_order_seq_cst);
    if (tripped_.load(std::memory_order_seq_cst)) {  // the safe value stays: the loop is broken
      writing_.store(false, std::memory_order_release);
      after_trip_.fetch_add(1, std::memory_order_relaxed);
      status = runtime::StepStatus::kFailed;
      continue;
    }
    DriveSample d;
    d.k = e.k;
    d.stamp_ns = e.stamp_ns;
    d.command = core_->Command(e.effort, &d.flags);
    const bool saturated = d.flags.has(messages::DriveFlag::kSaturated);
    if (saturated) ++saturated_;
    if (supervisor_.Record(e.k, saturated)) {  // the supervisor: the loop is lost
      saturation_by_window_.store(supervisor_.by_window(), std::memory_order_relaxed);
      tripped_at_k_.store(e.k, std::memory_order_relaxed);
      saturation_trip_.store(true, std::memory_order_relaxed);
      tripped_.store(true, std::memory_order_seq_cst);
      trips_.fetch_add(1, std::memory_order_relaxed);
      WriteSafe();
      writing_.store(false, std::memory_order_release);
      status = runtime::StepStatus::kFailed;
      continue;
    }
    if (!(stage_ ? stage_->Arrive(d.k, d.command) : device_->Write(d))) ++refused_;
    writing_.store(false, std::memory_order_release);
    done_ = e.k + 1;
    last_stamp_ns_.store(e.stamp_ns, std::memory_order_relaxed);
    if (realtime_) last_command_ns_.store(SteadyNs(), std::memory_order_release);
    if (status != runtime::StepStatus::kFailed) status = runtime::StepStatus::kOk;
  }
  return status;
}

void ActuatorOutput::SafeStop() noexcept {
  DriveSample d;
  d.k = done_.load();
  d.stamp_ns = last_stamp_ns_.load(std::memory_order_relaxed);
  d.command = core_->Safe();
  d.flags = messages::DriveFlag::kValid | messages::DriveFlag::kWatchdogSafe |
            messages::DriveFlag::kStopSafe;
  // A clocked device: its next ticks hold the safe value too, if its clock still runs.
  if (stage_) stage_->ArriveSafe(true);
  if (!device_->Write(d)) ++refused_;
  if (stage_) {
    // Renamed from .partial once the clock has served the run's ticks (s -> s + 1 for s up to
    // samples - 2: samples - 1 of them) with every row written; a write error fails the run.
    if (const std::string error = stage_->CommitRun(samples_ > 0 ? samples_ - 1 : 0);
        !error.empty())
      spdlog::error("actuator_output: {}", error);
    spdlog::info("actuator_output: DAC on the stage clock: {}", stage_->Summary());
  }
}

bool ActuatorOutput::Failed() const { return stage_ && !stage_->commit_error().empty(); }

std::string ActuatorOutput::last_error() const {
  if (!tripped_.load(std::memory_order_acquire)) {
    if (!stage_) return "";
    return stage_->commit_error().empty() ? stage_->last_error("DAC") : stage_->commit_error();
  }
  if (saturation_trip_.load(std::memory_order_relaxed))
    return "supervisor: the drive at its limit " + FormatNumber(core_->params().limit) + " for " +
           std::to_string(core_->params().saturation_trip_periods) +
           (saturation_by_window_.load(std::memory_order_relaxed)
                ? " of the last " + std::to_string(supervisor_.window()) +
                      " commands (not in a row)"
                : std::string(" commands in a row")) +
           " up to sample " + std::to_string(tripped_at_k_.load()) +
           ": the safe value is latched until the run ends (" + std::to_string(after_trip_.load()) +
           " later commands not applied)";
  return "watchdog: no command for " + std::to_string(watchdog_ns_ / 1000000) +
         " ms after sample " + std::to_string(tripped_at_k_.load()) +
         ": the safe value is latched until the run ends (" + std::to_string(after_trip_.load()) +
         " later commands not applied)";
}

runtime::Counters ActuatorOutput::counters() const {
  runtime::Counters c = device_ ? device_->counters() : runtime::Counters{};
  c.samples = done_.load();
  const auto& s = effort_.stats();
  c.sequence_gaps += s.sequence_gaps;
  c.invalid_dropped += s.invalid_dropped + s.regressions_dropped + after_trip_.load();
  c.window_dropped += s.window_dropped;
  c.invalid_dropped += s.foreign_dropped;  // not the deployment's writers
  c.missed_deadlines += s.deadline_missed;
  c.failed_writes += refused_.load();
  c.trips += trips_.load();
  if (stage_) {
    const uint64_t own = c.trips;  // a trip of ours latched the DAC: one trip, not two
    stage_->AddTo(c);
    if (own > 0) c.trips = own;
  }
  return c;
}

}  // namespace crest::components
