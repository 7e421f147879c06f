#include "scope/tuner.hpp"

#include <chrono>
#include <cmath>

#include "common/format.hpp"
#include "design/controller_design.hpp"

namespace crest::scope {

namespace {

// The scope's update ids start here, apart from crest launch --update's (1).
constexpr uint32_t kFirstScopeConfigId = 1000;

std::string RangeError(const char* name, double v) {
  if (std::isnan(v)) return std::string(name) + " is not a number";
  if (!(v >= 0.0 && v <= 1.0))
    return std::string(name) + " = " + FormatNumber(v) + " is outside [0, 1]";
  return {};
}

}  // namespace

Tuner::Tuner(components::ControllerParams params, const ScopeStore& store, uint64_t run_samples,
             double lead_s, double drive_limit)
    : params_(std::move(params)),
      drive_limit_(drive_limit),
      store_(store),
      run_samples_(run_samples),
      lead_s_(lead_s),
      next_id_(kFirstScopeConfigId) {}

TuneResult Tuner::Request(double gamma, double p) {
  TuneResult r;
  r.gamma = gamma;
  r.p = p;
  r.reason = RangeError("gamma", gamma);
  if (r.reason.empty()) r.reason = RangeError("p", p);
  if (r.reason.empty()) {
    std::lock_guard<std::mutex> one_at_a_time(certify_mutex_);
    const auto start = std::chrono::steady_clock::now();
    try {
      const crone::StabilityCertificate cert =
          design::CertifyWithFractions(params_.controller, gamma, p);
      if (!cert.certified())
        r.reason = "gamma = " + FormatNumber(gamma) + ", p = " + FormatNumber(p) +
                   " is not certified: " + cert.reason;
    } catch (const std::exception& e) {
      r.reason = e.what();
    }
    r.certify_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  r.config_id = next_id_++;
  messages::ControllerConfig c;
  c.kind = messages::ConfigKind::kFractions;
  c.gamma = gamma;
  c.p = p;
  PublishLocked(r, c);
  return r;
}

TuneResult Tuner::RequestReference(const std::string& map) {
  TuneResult r;
  try {
    const components::ReferenceParams reference = components::ReferenceFromText(
        map, "the scope's reference", store_.sample_rate_hz(), params_.travel_m);
    // As the controller will check it (its answer would refuse it).
    components::CheckReferenceDrive(reference, params_.controller, drive_limit_,
                                    "the scope's reference");
    r.reference = components::ReferenceText(reference);
  } catch (const std::exception& e) {
    r.reason = e.what();
  }
  const std::vector<messages::ConfigStatus> answers = store_.Answers();  // before mutex_, as State
  std::lock_guard<std::mutex> lock(mutex_);
  r.config_id = next_id_++;
  const Now now = RunningLocked(answers);
  r.gamma = now.gamma;
  r.p = now.p;
  messages::ControllerConfig c;
  c.kind = messages::ConfigKind::kReference;
  c.document = r.reference;
  PublishLocked(r, c);
  return r;
}

void Tuner::PublishLocked(TuneResult& r, messages::ControllerConfig c) {
  if (r.reason.empty()) {
    // Far enough ahead at the rate samples arrive now (lockstep runs faster than real time): the
    // controller certifies the change again before it schedules it, which takes it about as long
    // as it took here (twice that, for a host busier there than here); at least one telemetry
    // block past the newest sample seen.
    const double rate = std::max(store_.samples_per_s(), 1.0);
    r.apply_k = store_.next_k() + messages::kLoopBlockSamples +
                static_cast<uint64_t>(std::ceil((lead_s_ + 2.0 * r.certify_s) * rate));
    if (run_samples_ > 0 && r.apply_k >= run_samples_) {
      r.reason = "the run ends at sample " + std::to_string(run_samples_) +
                 ", before the change could be applied (at sample " + std::to_string(r.apply_k) +
                 ", far enough ahead for the controller to have it)";
    } else {
      r.published = true;
      c.k = r.apply_k;
      c.config_id = r.config_id;
      outgoing_.push_back(std::move(c));
    }
  }
  requests_.push_back(r);
}

std::optional<messages::ControllerConfig> Tuner::TakeOutgoing() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (outgoing_.empty()) return std::nullopt;
  const messages::ControllerConfig c = outgoing_.front();
  outgoing_.erase(outgoing_.begin());
  return c;
}

namespace {

// The controller's answer to a request, if it has come.
const messages::ConfigStatus* AnswerTo(const TuneResult& r,
                                       const std::vector<messages::ConfigStatus>& answers) {
  for (const messages::ConfigStatus& a : answers)
    if (a.config_id == r.config_id) return &a;
  return nullptr;
}

}  // namespace

Tuner::Now Tuner::Running() const {
  const std::vector<messages::ConfigStatus> answers = store_.Answers();
  std::lock_guard<std::mutex> lock(mutex_);
  return RunningLocked(answers);
}

Tuner::Now Tuner::RunningLocked(const std::vector<messages::ConfigStatus>& answers) const {
  Now now{params_.controller.controller.gamma, params_.controller.controller.p,
          components::ReferenceText(params_.reference)};
  for (const TuneResult& r : requests_) {
    const auto* a = AnswerTo(r, answers);
    if (!a || a->state != messages::ConfigState::kAccepted) continue;
    if (r.reference.empty()) {
      now.gamma = r.gamma;
      now.p = r.p;
    } else {
      now.reference = r.reference;
    }
  }
  return now;
}

nlohmann::json Tuner::State() const {
  const std::vector<messages::ConfigStatus> answers = store_.Answers();
  std::lock_guard<std::mutex> lock(mutex_);
  const Now now = RunningLocked(answers);
  nlohmann::json requests = nlohmann::json::array();
  for (const TuneResult& r : requests_) {
    nlohmann::json answer;
    if (const messages::ConfigStatus* a = AnswerTo(r, answers))
      answer = {{"accepted", a->state == messages::ConfigState::kAccepted},
                {"applied_at_k", a->applied_at_k},
                {"reason", messages::Text(a->reason)}};
    requests.push_back({{"config_id", r.config_id},
                        {"gamma", r.gamma},
                        {"p", r.p},
                        {"reference", r.reference},
                        {"published", r.published},
                        {"apply_k", r.apply_k},
                        {"reason", r.reason},
                        {"certify_s", r.certify_s},
                        {"answer", answer}});
  }
  return {{"gamma", now.gamma}, {"p", now.p}, {"reference", now.reference}, {"requests", requests}};
}

}  // namespace crest::scope
