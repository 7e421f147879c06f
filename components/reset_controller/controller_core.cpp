#include "reset_controller/controller_core.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "design/controller_design.hpp"
#include "io/json_util.hpp"

namespace crest::components {

using crone::kTwoPi;

Reference::Reference(const ReferenceParams& params, double sample_rate_hz)
    : p_(params), fs_(sample_rate_hz) {
  if (p_.kind == ReferenceKind::kScan) {
    scan_ = Trajectory::TriangularScan(
        p_.amplitude_m, p_.cycles,
        {p_.velocity_m_s, p_.acceleration_m_s2, p_.jerk_m_s3, p_.snap_m_s4}, p_.dwell_s);
    return;
  }
  if (p_.kind != ReferenceKind::kSine || !(p_.frequency_hz > 0.0)) return;
  const double samples = fs_ / p_.frequency_hz;
  const double period = std::round(samples);
  if (period < 2.0 || period > static_cast<double>(Excitation::kMaxTablePeriod) ||
      std::abs(samples - period) > 1e-9 * samples)
    return;
  sine_.resize(static_cast<size_t>(period));
  for (size_t m = 0; m < sine_.size(); ++m)
    sine_[m] = p_.amplitude_m * std::sin(kTwoPi * static_cast<double>(m) / period);
}

double Reference::At(uint64_t k) const noexcept {
  const double t = static_cast<double>(k) / fs_;
  if (p_.duration_s > 0.0 && p_.kind != ReferenceKind::kConstant && t >= p_.duration_s) return 0.0;
  switch (p_.kind) {
    case ReferenceKind::kNone:
      return 0.0;
    case ReferenceKind::kConstant:
      return p_.position_m;
    case ReferenceKind::kStep:
      return t >= p_.at_s ? p_.amplitude_m : 0.0;
    case ReferenceKind::kScan:
      return scan_.At(t).position;
    case ReferenceKind::kSine:
      if (!sine_.empty()) return sine_[static_cast<size_t>(k % sine_.size())];
      return p_.amplitude_m * std::sin(kTwoPi * p_.frequency_hz * t);
  }
  return 0.0;
}

MotionState Reference::ScanAt(double t) const noexcept {
  return p_.kind == ReferenceKind::kScan ? scan_.At(t) : MotionState{};
}

ControllerCore::ControllerCore(const ControllerParams& params, double sample_rate_hz)
    : reference_(std::make_unique<Reference>(params.reference, sample_rate_hz)),
      reference_data_(params.reference),
      feedforward_(params.feedforward),
      feedback_(params.feedback),
      sample_rate_hz_(sample_rate_hz),
      sample_time_s_(1.0 / sample_rate_hz),
      active_(std::make_unique<crone::DiscreteResetController>(params.controller.controller)),
      next_(std::make_unique<crone::DiscreteResetController>(params.controller.controller)),
      current_data_(params.controller.controller) {
  excitation_ = std::make_unique<Excitation>();
  next_excitation_ = std::make_unique<Excitation>();
}

bool ControllerCore::SetExcitation(const messages::ExcitationPlan& plan) {
  if (excitation_pending_.load(std::memory_order_acquire)) return false;
  // next_excitation_ is idle while nothing is pending: prepare it here, off the real-time path.
  next_excitation_->Set(plan, current_data_.sample_rate_hz);
  excitation_pending_.store(true, std::memory_order_release);
  return true;
}

LoopSample ControllerCore::Step(uint64_t k, double y) noexcept {
  if (slot_.load(std::memory_order_acquire) == kPending && k >= apply_k_) {
    if (pending_controller_) {
      next_->CopyStateFrom(*active_);
      active_.swap(next_);
    }
    if (pending_reference_) reference_.swap(next_reference_);
    applied_k_ = k;
    slot_.store(kApplied, std::memory_order_release);
  }
  if (excitation_pending_.load(std::memory_order_acquire)) {
    excitation_.swap(next_excitation_);
    excitation_pending_.store(false, std::memory_order_release);
  }
  LoopSample s;
  s.k = k;
  s.r = reference_->At(k);
  s.y = y;
  s.n = excitation_->At(k);
  s.e = s.r - (s.y + s.n);
  s.u = feedback_ ? active_->Step(s.e) : 0.0;
  s.reset = feedback_ && active_->reset_fired();
  if (feedforward_.enabled) {
    // The held u_k acts over [kT, (k+1)T) after the delay: the scan at the middle of that interval.
    const MotionState r = reference_->ScanAt(static_cast<double>(k) * sample_time_s_ +
                                             feedforward_.advance_s + 0.5 * sample_time_s_);
    s.u += (feedforward_.mass * r.acceleration + feedforward_.damping * r.velocity +
            feedforward_.stiffness * r.position) /
           feedforward_.gain;
  }
  return s;
}

bool ControllerCore::Schedule(const crone::DiscreteController& next, uint64_t apply_k) {
  if (slot_.load(std::memory_order_acquire) != kEmpty) return false;
  // next_ is idle while the slot is empty: configure it here, off the real-time path.
  next_->Configure(next);
  if (!next_->SameStructure(*active_)) {
    next_->Configure(current_data_);
    throw InvalidSpec(
        "the new controller has a different structure (sections or reset states) "
        "than the running one; it cannot take over its states");
  }
  next_data_ = next;
  pending_controller_ = true;
  pending_reference_ = false;
  Claim(apply_k);
  return true;
}

bool ControllerCore::ScheduleReference(const ReferenceParams& next, uint64_t apply_k) {
  if (slot_.load(std::memory_order_acquire) != kEmpty) return false;
  // Built here, off the real-time path (a sine's table, a scan's trajectory).
  next_reference_ = std::make_unique<Reference>(next, sample_rate_hz_);
  next_reference_data_ = next;
  pending_controller_ = false;
  pending_reference_ = true;
  Claim(apply_k);
  return true;
}

void ControllerCore::Claim(uint64_t apply_k) {
  apply_k_ = apply_k;
  slot_.store(kPending, std::memory_order_release);
}

std::optional<uint64_t> ControllerCore::TakeApplied() noexcept {
  if (slot_.load(std::memory_order_acquire) != kApplied) return std::nullopt;
  if (pending_controller_) std::swap(current_data_, next_data_);
  if (pending_reference_) std::swap(reference_data_, next_reference_data_);
  const uint64_t k = applied_k_;
  slot_.store(kEmpty, std::memory_order_release);
  return k;
}

UpdateDecision DecideFractionsUpdate(const io::ControllerFile& file,
                                     const crone::DiscreteController& current, double gamma,
                                     double p, bool allow_uncertified) {
  UpdateDecision d;
  const crone::StabilityCertificate cert = design::CertifyWithFractions(file, gamma, p);
  if (!cert.certified()) {
    if (!allow_uncertified) {
      d.reason = "gamma = " + FormatNumber(gamma) + ", p = " + FormatNumber(p) +
                 " is not certified: " + cert.reason;
      return d;
    }
    d.uncertified = true;
  }
  d.next = crone::WithResetFractions(current, gamma, p);
  d.accepted = true;
  return d;
}

UpdateDecision DecideFileUpdate(const io::ControllerFile& running, const std::string& document,
                                const std::string& source, bool allow_uncertified) {
  UpdateDecision d;
  const io::ControllerFile next =
      io::ControllerFromJson(io::ParseJson(document, source), source);  // throws: named
  std::string why;
  if (next.controller.sample_rate_hz != running.controller.sample_rate_hz) {
    why = "it is discretised at " + FormatNumber(next.controller.sample_rate_hz) +
          " Hz, the loop runs at " + FormatNumber(running.controller.sample_rate_hz) + " Hz";
  } else if (next.latency_budget_samples != running.latency_budget_samples) {
    why = "it is designed for a latency budget of " + std::to_string(next.latency_budget_samples) +
          " samples, the loop runs with " + std::to_string(running.latency_budget_samples);
  } else if (!io::IsCertified(next)) {
    why = "it is not certified (" + io::UncertifiedReason(next) + ")";
  } else if (const design::CertificateCheck check = design::VerifyCertificate(next);
             !check.verified) {
    why = "its certificate does not verify: " + check.refusal;
  } else if (const nlohmann::json a = io::ControllerToJson(next)["certification_basis"],
             b = io::ControllerToJson(running)["certification_basis"];
             a.value("plant", nlohmann::json()) != b.value("plant", nlohmann::json()) ||
             a.value("measured_plant", nlohmann::json()) !=
                 b.value("measured_plant", nlohmann::json()) ||
             a.value("delay", nlohmann::json()) != b.value("delay", nlohmann::json())) {
    why =
        "its certificate is for another loop (certification_basis: plant or delay) than the "
        "running controller's, which the deployment was checked against at start";
  }
  if (!why.empty()) {
    if (!allow_uncertified) {
      d.reason = "the new controller file is refused: " + why;
      return d;
    }
    d.uncertified = true;
  }
  d.next = next.controller;
  d.accepted = true;
  return d;
}

}  // namespace crest::components
