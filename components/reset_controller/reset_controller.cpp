#include "reset_controller/reset_controller.hpp"

#include <spdlog/spdlog.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <thread>

#include "actuator_output/actuator_params.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
#include "io/controller_file.hpp"
#include "io/json_util.hpp"

namespace crest::components {

void ResetController::Configure(runtime::ComponentContext& ctx) {
  run_ = ctx.run();
  params_ = components::LoadControllerParams(ctx.params_file(), run_.sample_rate_hz,
                                             run_.latency_budget_samples);
  const bool allow = run_.allow_uncertified || params_.allow_uncertified;
  if (!io::IsCertified(params_.controller)) {
    const std::string reason = io::UncertifiedReason(params_.controller);
    if (!allow) {
      throw NotCertified(params_.controller_source + ": the controller is not certified (" +
                         reason +
                         "); refusing to run it. Start with --allow-uncertified to run it anyway.");
    }
    spdlog::warn(
        "reset_controller: running the UNCERTIFIED controller {} ({}) because uncertified "
        "controllers were allowed",
        params_.controller_source, reason);
  }
  core_ = std::make_unique<components::ControllerCore>(params_, run_.sample_rate_hz);
  // The actuator's limit bounds what a live reference may ask for (CheckReferenceDrive).
  drive_limit_ = components::DriveLimitOf(ctx.deploy().params);
  position_ = ctx.Subscribe<messages::Position>(topics::kPosition);
  plan_ = ctx.Subscribe<messages::ExcitationPlan>(topics::kExcitationPlan);
  config_ = ctx.Subscribe<messages::ControllerConfig>(topics::kControllerConfig);
  // The launcher of this host (the configuration host) is heard before the start: it sends its
  // update or a probe (runtime::Launcher::Start); the gate admits that writer alone from then on.
  config_writers_ = run_.with_launcher ? 1 : 0;
  effort_ = ctx.Publish<messages::ControlEffort>(topics::kControlEffort);
  signals_ = ctx.Publish<messages::LoopSignals>(topics::kLoopSignals);
  status_ = ctx.Publish<messages::ConfigStatus>(topics::kConfigStatus);
  expected_effort_readers_ = ctx.ExpectedReaders(topics::kControlEffort);
  expected_signal_readers_ = ctx.ExpectedReaders(topics::kLoopSignals);
  expected_position_writers_ = ctx.ExpectedWriters(topics::kPosition);
  // The plan comes from the identifier: wait for it only when the deployment has one.
  wait_for_plan_ =
      params_.excitation_from_identifier && ctx.ExpectedWriters(topics::kExcitationPlan) > 0;
  blocks_ = std::make_unique<runtime::SpscQueue<messages::LoopSignals>>(1024);
  block_.count = 0;
}

bool ResetController::Ready() {
  const bool peers = effort_.matched_readers() >= expected_effort_readers_ &&
                     signals_.matched_readers() >= expected_signal_readers_ &&
                     position_.matched_writers() >= expected_position_writers_;
  // An update sent before the start is decided before the first sample, as crest simulate's is.
  return peers && (plan_received_ || !wait_for_plan_) &&
         config_.gate()->heard() >= config_writers_ &&
         ((config_received_ && !certifying_) || !run_.expect_config);
}

void ResetController::FlushBlock() noexcept {
  if (block_.count == 0) return;
  if (!blocks_->Push(block_)) {
    // The queue is full: in lockstep nothing may be lost, so publish here; in realtime count it.
    ++telemetry_direct_;
    signals_.Write(block_);
  }
  block_.count = 0;
}

// The last, partial block, and then up to 250 ms for its readers to have it: a process that exits
// right after a write can take the sample with it (seen under load: the record short of the
// samples computed by the last block). Not longer: a reader that died never acknowledges.
void ResetController::SafeStop() noexcept {
  FlushBlock();
  messages::LoopSignals b;  // Step has stopped: this thread may publish what Poll would
  while (blocks_->Pop(b)) signals_.Write(b);
  for (int i = 0; i < 50 && !signals_.Acknowledged(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

runtime::StepStatus ResetController::Step() noexcept {
  messages::Position p;
  runtime::StepStatus status = runtime::StepStatus::kNoInput;
  while (position_.Take(p) == transport::ReadStatus::kNew) {
    if (stopped_.load(std::memory_order_relaxed) || !Supervise(p, 0.0)) {
      status = runtime::StepStatus::kFailed;
      continue;
    }
    const crone::LoopSample s = core_->Step(p.k, p.position_m);
    if (!Supervise(p, s.u)) {
      status = runtime::StepStatus::kFailed;
      continue;
    }
    messages::ControlEffort e;
    e.k = p.k;
    e.stamp_ns = p.stamp_ns;
    e.effort = s.u;
    e.flags = s.reset ? messages::EffortFlag::kValid | messages::EffortFlag::kResetFired
                      : messages::EffortFlag::kValid;
    effort_.Write(e);
    if (block_.count == 0) {
      block_.k = s.k;
      block_.stamp_ns = p.stamp_ns;
    }
    const uint32_t i = block_.count++;
    block_.r[i] = s.r;
    block_.y[i] = s.y;
    block_.n[i] = s.n;
    block_.e[i] = s.e;
    block_.u[i] = s.u;
    block_.reset[i] = s.reset ? 1 : 0;
    if (block_.count == static_cast<uint32_t>(params_.loop_signals_block) ||
        (run_.samples > 0 && s.k + 1 >= run_.samples))
      FlushBlock();
    done_.store(s.k + 1, std::memory_order_release);
    status = runtime::StepStatus::kOk;
  }
  return status;
}

void ResetController::Answer(uint32_t config_id, bool accepted, uint64_t applied_at_k,
                             const std::string& reason) {
  messages::ConfigStatus s;
  s.k = config_id;  // one answer per configuration, in order
  s.config_id = config_id;
  s.state = accepted ? messages::ConfigState::kAccepted : messages::ConfigState::kRejected;
  s.applied_at_k = applied_at_k;
  messages::SetText(s.reason, reason);
  status_.Write(s);
  const auto origin = origins_.find(config_id);
  const std::string from = origin == origins_.end() ? "" : " from " + origin->second;
  if (!accepted) {
    spdlog::warn("reset_controller: configuration {}{} refused: {}", config_id, from, reason);
    std::lock_guard<std::mutex> lock(error_mutex_);
    last_error_ = "configuration " + std::to_string(config_id) + " refused: " + reason;
  } else {
    spdlog::info("reset_controller: configuration {}{} applied at sample {}", config_id, from,
                 applied_at_k);
  }
}

void ResetController::FinishCertifying() {
  if (!certifying_ ||
      certifying_->decision.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return;
  const messages::ControllerConfig c = certifying_->config;
  try {
    const components::UpdateDecision d = certifying_->decision.get();
    if (!d.accepted) {
      Answer(c.config_id, false, 0, d.reason);
    } else {
      if (d.uncertified && c.kind == messages::ConfigKind::kFractions)
        spdlog::warn("reset_controller: applying UNCERTIFIED gamma {} p {}", c.gamma, c.p);
      else if (d.uncertified)
        spdlog::warn(
            "reset_controller: applying the UNCERTIFIED controller file of configuration "
            "{}",
            c.config_id);
      if (core_->Schedule(d.next, c.k))
        pending_config_id_ = c.config_id;
      else
        Answer(c.config_id, false, 0, "another update is still pending");
    }
  } catch (const std::exception& e) {
    Answer(c.config_id, false, 0, e.what());
  }
  certifying_.reset();
}

void ResetController::HandleConfig(const messages::ControllerConfig& c) {
  if (certifying_) {  // one certificate at a time (the SDP solver is not reentrant), in order
    waiting_configs_.push_back(c);
    return;
  }
  const bool allow = run_.allow_uncertified || params_.allow_uncertified;
  try {
    if (c.kind == messages::ConfigKind::kReference) {
      const std::string source = "configuration " + std::to_string(c.config_id);
      const components::ReferenceParams r =
          components::ReferenceFromText(c.document, source, run_.sample_rate_hz, params_.travel_m);
      // What the stage can do besides its travel: the drive to hold the reference.
      components::CheckReferenceDrive(r, params_.controller, drive_limit_, source);
      if (!core_->ScheduleReference(r, c.k)) {
        Answer(c.config_id, false, 0, "another update is still pending");
        return;
      }
      pending_config_id_ = c.config_id;
      return;
    }
    // Certified off this thread (a certificate takes about 0.1 s); FinishCertifying schedules it.
    if (c.kind == messages::ConfigKind::kFractions) {
      certifying_ =
          Certifying{c, std::async(std::launch::async, [file = params_.controller,
                                                        current = core_->current(), c, allow] {
                       return components::DecideFractionsUpdate(file, current, c.gamma, c.p, allow);
                     })};
    } else {
      certifying_ = Certifying{
          c, std::async(std::launch::async, [running = params_.controller, c, allow] {
            return components::DecideFileUpdate(
                running, c.document, "configuration " + std::to_string(c.config_id), allow);
          })};
    }
  } catch (const std::exception& e) {
    Answer(c.config_id, false, 0, e.what());
  }
}

void ResetController::Poll() {
  // A plan waits here while the previous one has not been taken up by Step yet (newest wins).
  messages::ExcitationPlan plan;
  // Without excitation_from_identifier plans are not ours to inject: taking one would make the run
  // depend on when it arrived (and differ from crest simulate, which injects none).
  while (plan_.Take(plan) == transport::ReadStatus::kNew) {
    if (params_.excitation_from_identifier) {
      waiting_plan_ = plan;
    } else if (!plan_ignored_) {
      spdlog::info(
          "reset_controller: excitation plan {} ignored (excitation_from_identifier is false)",
          plan.plan_id);
      plan_ignored_ = true;
    }
  }
  if (waiting_plan_) {
    try {
      if (core_->SetExcitation(*waiting_plan_)) {
        plan_received_ = true;
        spdlog::info("reset_controller: excitation plan {} with {} lines from sample {}",
                     waiting_plan_->plan_id, waiting_plan_->lines, waiting_plan_->start_k);
        waiting_plan_.reset();
      }
    } catch (const InvalidSpec& e) {
      waiting_plan_.reset();
      std::lock_guard<std::mutex> lock(error_mutex_);
      last_error_ = e.what();
      spdlog::error("reset_controller: excitation plan refused: {}", e.what());
    }
  }
  messages::ControllerConfig config;
  while (config_.Take(config) == transport::ReadStatus::kNew) {
    config_received_ = true;
    // Who sent it goes into the run's log with its answer (issue 35, item 1): whatever it claims,
    // only printable characters.
    std::string origin = messages::Text(config.origin);
    for (char& ch : origin)
      if (!std::isprint(static_cast<unsigned char>(ch))) ch = '?';
    origins_[config.config_id] = origin.empty() ? "(no origin given)" : origin;
    if (origins_.size() > 256) origins_.erase(origins_.begin());
    HandleConfig(config);
  }
  FinishCertifying();
  while (!certifying_ && !waiting_configs_.empty()) {
    const messages::ControllerConfig next = waiting_configs_.front();
    waiting_configs_.pop_front();
    HandleConfig(next);
    FinishCertifying();
  }
  if (const auto applied = core_->TakeApplied()) Answer(pending_config_id_, true, *applied, "");
  messages::LoopSignals b;
  while (blocks_->Pop(b)) signals_.Write(b);
}

bool ResetController::Finished() const {
  return run_.samples > 0 && done_.load(std::memory_order_acquire) >= run_.samples &&
         blocks_->Empty();
}

runtime::Counters ResetController::counters() const {
  runtime::Counters c;
  c.samples = done_.load();
  const auto& s = position_.stats();
  c.sequence_gaps = s.sequence_gaps;
  c.invalid_dropped = s.invalid_dropped + s.regressions_dropped + plan_.stats().invalid_dropped +
                      config_.stats().invalid_dropped;
  c.window_dropped += s.window_dropped;
  // Not the deployment's writers: forged samples, and updates from anyone but a launcher.
  c.invalid_dropped += s.foreign_dropped + config_.stats().foreign_dropped;
  c.missed_deadlines = s.deadline_missed;
  c.failed_writes = effort_.failed_writes() + signals_.failed_writes() + status_.failed_writes();
  c.trips = stopped_.load(std::memory_order_acquire) ? 1 : 0;
  return c;
}

// The supervisor: a position without its valid flag (a diverged stage, an encoder fault), beyond
// the travel, or a command that is not finite trips it: no command is computed or sent from then
// on, the component fails, and the stage's watchdogs drive the safe value and latch it.
bool ResetController::Supervise(const messages::Position& p, double u) noexcept {
  Trip trip = Trip::kNone;
  double value = 0.0;
  if (!p.flags.has(messages::PositionFlag::kValid)) {
    trip = Trip::kInvalid;
  } else if (!(std::abs(p.position_m) <= params_.travel_m)) {
    trip = Trip::kTravel, value = p.position_m;
  } else if (!std::isfinite(u)) {
    trip = Trip::kNonFinite, value = u;
  }
  if (trip == Trip::kNone) return true;
  if (!stopped_.exchange(true, std::memory_order_acq_rel)) {
    invalid_at_k_.store(p.k);
    trip_value_.store(value);
    trip_.store(trip, std::memory_order_release);
  }
  return false;
}

std::string ResetController::last_error() const {
  if (stopped_.load(std::memory_order_acquire)) {
    const std::string k = std::to_string(invalid_at_k_.load());
    switch (trip_.load(std::memory_order_acquire)) {
      case Trip::kTravel:
        return "supervisor: |y| = " + FormatNumber(std::abs(trip_value_.load())) + " m at sample " +
               k + " is beyond the travel " + FormatNumber(params_.travel_m) +
               " m: no command computed from it or after it";
      case Trip::kNonFinite:
        return "supervisor: the command computed from sample " + k +
               " is not finite: no command sent from it or after it";
      default:
        return "the position of sample " + k +
               " is not valid (the encoder's flag): no command computed from it or after it";
    }
  }
  std::lock_guard<std::mutex> lock(error_mutex_);
  return last_error_;
}

}  // namespace crest::components
