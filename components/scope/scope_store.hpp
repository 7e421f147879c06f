#pragma once
// What the live scope shows, kept as the telemetry arrives: the last samples of the loop signals
// (a ring of fixed size, allocated once), every component's last status, the identified
// frequency-response lines and the controller's answers to updates. Whoever reads the bus (the
// launcher's thread, or crest scope's) adds; the HTTP server's threads read the JSON views. Thread
// safe; nothing here is on the real-time path (it sees only telemetry, after the loop sent it).
//
//   ScopeStore store(spec.Components(), spec.sample_rate_hz);
//   store.Add(block);                        // messages::LoopSignals, ComponentStatus, ...
//   store.Signals(/*last=*/4000, /*points=*/1500);   // /api/signals
#include <chrono>
#include <complex>
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/controller_file.hpp"
#include "transport/messages.hpp"

namespace crest::scope {

// A line whose coherence is below this is marked: its estimate is not to be trusted as a line of
// the loop (noise, a harmonic or a reset dominates the output at that frequency).
inline constexpr double kLowCoherence = 0.9;

// One frequency function's values as the scope serves them: {"magnitude_db", "phase_deg"
// (unwrapped from the first finite value), "re", "im"}; a non-finite value is null in each list
// (shown as missing, never dropped, so the lists stay aligned with their frequencies).
nlohmann::json FunctionJson(const std::vector<std::complex<double>>& values);

// The describing-function prediction of a controller file (studies::PredictedLoop) on a log grid
// of `points` frequencies from f_min_hz to f_max_hz: {"hz", "functions": {s, t, l}}; null when the
// file has no certification basis to predict with.
nlohmann::json PredictionJson(const io::ControllerFile& file, double f_min_hz, double f_max_hz,
                              int points = 200);

class ScopeStore {
 public:
  // components: the deployment's, in the order the status lists them; history: samples kept.
  ScopeStore(std::vector<std::string> components, double sample_rate_hz,
             size_t history = size_t{1} << 18);

  void Add(const messages::LoopSignals& block);
  void Add(const messages::ComponentStatus& status);  // "launcher" and "scope" are left out
  void Add(const messages::FrequencyResponse& line);
  void Add(const messages::ConfigStatus& answer);

  // /api/status: {"components": [{name, heard, silent_s, state, samples, rate_hz, late,
  // missed_deadlines, sequence_gaps, dropped, failed_writes, trips, step_time_*_us, last_error}],
  // "next_k", "samples_per_s"}. A component not heard from has heard false; one silent for more
  // than a second is "silent".
  nlohmann::json Status() const;

  // /api/signals: the last `last` samples (at most the history), every `every`-th one so that at
  // most `points` are sent, on samples k divisible by every (the points do not jitter as the window
  // moves): {"next_k", "every", "sample_rate_hz", "k": [], "r", "y", "e", "u", "resets": [k of
  // every reset in the window, at most points of them], "reset_u": [u at each],
  // "resets_in_window"}.
  nlohmann::json Signals(uint64_t last, size_t points) const;

  // /api/frequency: the identified lines in frequency order, for S, T and L each magnitude (dB) and
  // phase (degrees, unwrapped from the lowest line), the coherence and "low_coherence".
  nlohmann::json Frequency() const;

  // The controller's answers to updates, in arrival order.
  std::vector<messages::ConfigStatus> Answers() const;

  // The next sample the loop will record (one past the newest seen), and the rate at which
  // samples arrive (per second of wall time, over the last second or so; 0 before two blocks).
  uint64_t next_k() const;
  double sample_rate_hz() const { return sample_rate_hz_; }
  double samples_per_s() const;

 private:
  struct Row {
    uint64_t k;
    double r, y, e, u;
    bool reset;
  };
  struct Seen {
    messages::ComponentStatus status{};
    std::chrono::steady_clock::time_point at{};
  };
  using Clock = std::chrono::steady_clock;
  double samples_per_s_locked() const;

  mutable std::mutex mutex_;
  std::vector<std::string> components_;
  double sample_rate_hz_;
  std::vector<Row> ring_;  // ring_[k % size]
  uint64_t next_k_ = 0;
  std::vector<std::pair<std::string, Seen>> status_;
  std::vector<messages::FrequencyResponse> lines_;
  std::vector<messages::ConfigStatus> answers_;
  // (when, next_k) about every 100 ms, over the last two seconds: the arrival rate.
  std::vector<std::pair<Clock::time_point, uint64_t>> arrivals_;
};

}  // namespace crest::scope
