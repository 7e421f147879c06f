#pragma once
// The scope's tuning panel, on the server: a new gamma and p is certified first, with the
// certificate the deploy gate and the controller itself use (design::CertifyWithFractions on the
// controller file's certification basis); only a certified change is queued for the bus, at a
// sample far enough ahead that the controller has it before then. A refused one says why, and
// nothing is sent.
//
//   Tuner tuner(params.controller, store);
//   TuneResult r = tuner.Request(gamma, p);       // an HTTP thread
//   while (auto c = tuner.TakeOutgoing()) config_out.Write(*c);   // the bus's thread
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "io/controller_file.hpp"
#include "scope/scope_store.hpp"

namespace crest::scope {

struct TuneResult {
  bool published = false;  // certified and queued
  uint32_t config_id = 0;  // the update's id (its answer carries it)
  uint64_t apply_k = 0;    // the sample it is applied at
  double gamma = 0.0, p = 0.0;
  std::string reason;      // why refused
  double certify_s = 0.0;  // how long the certificate took
};

class Tuner {
 public:
  // file: the running controller (its gamma and p are the panel's start); store: where the loop's
  // newest sample and rate are read, and the answers. lead_s: how far ahead, in wall time at the
  // rate the samples arrive, an update is scheduled, beyond twice the time its certificate took.
  // run_samples: the run's length (0: not known); a change that would come after it is refused.
  Tuner(io::ControllerFile file, const ScopeStore& store, uint64_t run_samples = 0,
        double lead_s = 0.25);

  // Certifies gamma and p (each finite, in [0, 1]); when certified, queues the update for a sample
  // lead_s ahead of the newest one seen. Never throws.
  TuneResult Request(double gamma, double p);

  // The next update to publish, once.
  std::optional<messages::ControllerConfig> TakeOutgoing();

  // {"gamma", "p" (what runs now: the file's, then each accepted update's), "requests":
  // [{config_id, gamma, p, published, apply_k, reason, answer: {accepted, applied_at_k, reason} or
  // null}]}.
  nlohmann::json State() const;

  // What runs now: the file's gamma and p, then each accepted update's.
  std::pair<double, double> Running() const;

 private:
  std::pair<double, double> RunningLocked(const std::vector<messages::ConfigStatus>& answers) const;

  io::ControllerFile file_;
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
