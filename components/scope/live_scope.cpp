#include "scope/live_scope.hpp"

#include <chrono>
#include <thread>

#include "actuator_output/actuator_params.hpp"
#include "reset_controller/controller_params.hpp"
#include "runtime/status_seal.hpp"

namespace crest::scope {

namespace {

template <typename T>
std::function<void(const T&)> Both(std::function<void(const T&)> first, ScopeStore& store) {
  return [first = std::move(first), &store](const T& m) {
    store.Add(m);
    if (first) first(m);
  };
}

}  // namespace

LiveScope::LiveScope(const runtime::DeploySpec& spec, const std::string& listen, bool tuning,
                     uint64_t run_samples)
    : seal_(spec) {
  store_ = std::make_unique<ScopeStore>(spec.Components(), spec.sample_rate_hz);
  nlohmann::json controller;
  ScopeInfo info;
  if (const auto it = spec.params.find("reset_controller"); it != spec.params.end()) {
    const components::ControllerParams cp = components::LoadControllerParams(
        it->second, spec.sample_rate_hz, spec.latency_budget_samples);
    controller = {{"source", cp.controller_source},
                  {"gamma", cp.controller.controller.gamma},
                  {"p", cp.controller.controller.p},
                  {"reference", components::ReferenceText(cp.reference)}};
    // From fs / 20000 (1 Hz at 20 kHz) to Nyquist.
    info.prediction =
        PredictionJson(cp.controller, spec.sample_rate_hz / 20000.0, spec.sample_rate_hz / 2.0);
    if (tuning)
      tuner_ = std::make_unique<Tuner>(cp, *store_, run_samples, 0.25,
                                       components::DriveLimitOf(spec.params));
  }
  info.deployment = {{"deploy", spec.name},
                     {"file", spec.file.string()},
                     {"mode", std::string(transport::ToString(spec.mode))},
                     {"sample_rate_hz", spec.sample_rate_hz},
                     {"domain_id", spec.domain_id},
                     {"run", spec.run_id.empty() ? "" : runtime::RunTag(spec.run_id)},
                     {"components", spec.Components()},
                     {"controller", controller}};
  server_ = std::make_unique<ScopeServer>(listen, *store_, tuner_.get(), std::move(info),
                                          tuner_ ? MakeToken() : std::string());
}

LiveScope::~LiveScope() = default;

runtime::LaunchEvents LiveScope::Feed(runtime::LaunchEvents e) {
  e.signals = Both(std::move(e.signals), *store_);
  e.status = Both(std::move(e.status), *store_);
  e.response = Both(std::move(e.response), *store_);
  e.answer = Both(std::move(e.answer), *store_);
  Tuner* tuner = tuner_.get();
  e.outgoing = [tuner]() -> std::optional<messages::ControllerConfig> {
    return tuner ? tuner->TakeOutgoing() : std::nullopt;
  };
  return e;
}

void LiveScope::Attach(transport::Bus& bus, const std::atomic<bool>& stop, double duration_s) {
  auto signals = bus.CreateSubscriber<messages::LoopSignals>();
  auto statuses = bus.CreateSubscriber<messages::ComponentStatus>();
  auto responses = bus.CreateSubscriber<messages::FrequencyResponse>();
  auto answers = bus.CreateSubscriber<messages::ConfigStatus>();
  const auto start = std::chrono::steady_clock::now();
  while (!stop.load()) {
    messages::LoopSignals block;
    while (signals.Take(block) == transport::ReadStatus::kNew) store_->Add(block);
    messages::ComponentStatus s;
    while (statuses.Take(s) == transport::ReadStatus::kNew)
      if (seal_.Admit(s)) store_->Add(s);
    messages::FrequencyResponse fr;
    while (responses.Take(fr) == transport::ReadStatus::kNew) store_->Add(fr);
    messages::ConfigStatus a;
    while (answers.Take(a) == transport::ReadStatus::kNew) store_->Add(a);
    if (duration_s > 0.0 &&
        std::chrono::steady_clock::now() - start > std::chrono::duration<double>(duration_s))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace crest::scope
