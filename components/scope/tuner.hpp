#pragma once
// The scope's tuning panel, on the server: a new gamma and p is certified first, with the
// certificate the deploy gate and the controller itself use (design::CertifyWithFractions on the
// controller file's certification basis); a new reference is read as the parameter file's is and
// must stay within the supervisor's travel. Only such a change is queued for the bus, at a sample
// far enough ahead that the controller has it before then. A refused one says why, and nothing is
// sent.
//
//   Tuner tuner(params, store);
//   TuneResult r = tuner.Request(gamma, p);       // an HTTP thread
//   TuneResult q = tuner.RequestReference("{kind: constant, position_m: 2e-6}");
//   while (auto c = tuner.TakeOutgoing()) config_out.Write(*c);   // the bus's thread
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "reset_controller/controller_params.hpp"
#include "scope/scope_store.hpp"

namespace crest::scope {

struct TuneResult {
  bool published = false;  // certified and queued
  uint32_t config_id = 0;  // the update's id (its answer carries it)
  uint64_t apply_k = 0;    // the sample it is applied at
  double gamma = 0.0, p = 0.0;
  std::string reference;   // a reference change: its map (components::ReferenceText); else empty
  std::string reason;      // why refused
  double certify_s = 0.0;  // how long the certificate took
};

class Tuner {
 public:
  // params: the running controller's (its gamma, p and reference are the panel's start, its
  // travel bounds a reference); store: where the loop's newest sample and rate are read, and the
  // answers. lead_s: how far ahead, in wall time at the rate the samples arrive, an update is
  // scheduled, beyond twice the time its certificate took. run_samples: the run's length (0: not
  // known); a change that would come after it is refused.
  // drive_limit: the actuator's (0: none), which a reference may not need more than.
  Tuner(components::ControllerParams params, const ScopeStore& store, uint64_t run_samples = 0,
        double lead_s = 0.25, double drive_limit = 0.0);

  // Certifies gamma and p (each finite, in [0, 1]); when certified, queues the update for a sample
  // lead_s ahead of the newest one seen. Never throws.
  TuneResult Request(double gamma, double p);
  // A new reference: its map as YAML or JSON text ({"kind": "step", "amplitude_m": 1e-6, ...}),
  // queued like a certified gamma and p. Never throws.
  TuneResult RequestReference(const std::string& map);

  // The next update to publish, once.
  std::optional<messages::ControllerConfig> TakeOutgoing();

  // {"gamma", "p", "reference" (what runs now: the parameters', then each accepted update's),
  // "requests": [{config_id, gamma, p, reference, published, apply_k, reason, answer: {accepted,
  // applied_at_k, reason} or null}]}.
  nlohmann::json State() const;

  // What runs now: the parameters' gamma, p and reference, then each accepted update's.
  struct Now {
    double gamma = 0.0, p = 0.0;
    std::string reference;
  };
  Now Running() const;

 private:
  Now RunningLocked(const std::vector<messages::ConfigStatus>& answers) const;
  // Schedules a checked change lead_s (plus twice its certificate's time) ahead, or refuses it
  // when the run would end first; then records it. Under mutex_.
  void PublishLocked(TuneResult& r, messages::ControllerConfig c);

  components::ControllerParams params_;
  double drive_limit_ = 0.0;
  const ScopeStore& store_;
  uint64_t run_samples_;
  double lead_s_;
  mutable std::mutex mutex_;
  std::mutex certify_mutex_;  // one certificate at a time (the SDP solver is not reentrant)
  std::vector<TuneResult> requests_;
  std::vector<messages::ControllerConfig> outgoing_;
  uint32_t next_id_;
};

}  // namespace crest::scope
