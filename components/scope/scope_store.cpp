#include "scope/scope_store.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

#include "crone/core/types.hpp"
#include "studies/identification.hpp"

namespace crest::scope {

using nlohmann::json;

json FunctionJson(const std::vector<std::complex<double>>& values) {
  json mag = json::array(), phase = json::array(), re = json::array(), im = json::array();
  const std::vector<double> unwrapped = crone::UnwrappedPhase(values);
  for (size_t i = 0; i < values.size(); ++i) {
    const std::complex<double> v = values[i];
    const bool finite = !std::isnan(unwrapped[i]);
    mag.push_back(finite && std::abs(v) > 0.0 ? json(crone::MagnitudeToDb(std::abs(v))) : json());
    phase.push_back(finite ? json(crone::RadToDeg(unwrapped[i])) : json());
    re.push_back(finite ? json(v.real()) : json());
    im.push_back(finite ? json(v.imag()) : json());
  }
  return {{"magnitude_db", mag}, {"phase_deg", phase}, {"re", re}, {"im", im}};
}

json PredictionJson(const io::ControllerFile& file, double f_min_hz, double f_max_hz, int points) {
  if (!file.basis) return json();
  const auto loop = studies::PredictedLoop(file);
  json hz = json::array();
  std::vector<std::complex<double>> s, t, l;
  for (int i = 0; i < points; ++i) {
    const double f =
        f_min_hz * std::pow(f_max_hz / f_min_hz, static_cast<double>(i) / (points - 1));
    const std::complex<double> L = loop(crone::HzToRadS(f));
    hz.push_back(f);
    l.push_back(L);
    s.push_back(1.0 / (1.0 + L));
    t.push_back(L / (1.0 + L));
  }
  // The margins of the same loop over the same band: what the page prints beside the lines.
  return {{"hz", hz},
          {"functions", {{"s", FunctionJson(s)}, {"t", FunctionJson(t)}, {"l", FunctionJson(l)}}},
          {"margins", studies::PredictedMarginsJson(studies::PredictMargins(
                          file, crone::HzToRadS(f_min_hz), crone::HzToRadS(f_max_hz)))}};
}

ScopeStore::ScopeStore(std::vector<std::string> components, double sample_rate_hz, size_t history)
    : components_(std::move(components)),
      sample_rate_hz_(sample_rate_hz),
      ring_(std::max<size_t>(history, messages::kLoopBlockSamples)) {
  for (const std::string& c : components_) status_.push_back({c, {}});
}

void ScopeStore::Add(const messages::LoopSignals& b) {
  std::lock_guard<std::mutex> lock(mutex_);
  const uint32_t n = std::min<uint32_t>(b.count, messages::kLoopBlockSamples);
  for (uint32_t i = 0; i < n; ++i)
    ring_[(b.k + i) % ring_.size()] = {b.k + i, b.r[i], b.y[i], b.e[i], b.u[i], b.reset[i] != 0};
  next_k_ = std::max(next_k_, b.k + n);
  const Clock::time_point now = Clock::now();
  if (arrivals_.empty() || now - arrivals_.back().first > std::chrono::milliseconds(100)) {
    arrivals_.push_back({now, next_k_});
    if (arrivals_.size() > 20) arrivals_.erase(arrivals_.begin());
  }
}

void ScopeStore::Add(const messages::ComponentStatus& s) {
  const std::string name = messages::Text(s.name);
  if (name == "launcher" || name == "scope") return;
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = std::find_if(status_.begin(), status_.end(),
                         [&](const auto& entry) { return entry.first == name; });
  if (it == status_.end()) it = status_.insert(status_.end(), {name, {}});
  it->second = {s, Clock::now()};
}

void ScopeStore::Add(const messages::FrequencyResponse& line) {
  std::lock_guard<std::mutex> lock(mutex_);
  // A line published again (the identifier's last word on it) replaces the earlier one.
  auto it = std::find_if(lines_.begin(), lines_.end(), [&](const auto& l) {
    return l.plan_id == line.plan_id && l.index == line.index;
  });
  if (it != lines_.end()) {
    *it = line;
  } else {
    lines_.push_back(line);
  }
  std::stable_sort(lines_.begin(), lines_.end(),
                   [](const auto& a, const auto& b) { return a.frequency_hz < b.frequency_hz; });
}

void ScopeStore::Add(const messages::ConfigStatus& answer) {
  std::lock_guard<std::mutex> lock(mutex_);
  answers_.push_back(answer);
}

json ScopeStore::Status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  json components = json::array();
  const Clock::time_point now = Clock::now();
  for (const auto& [name, seen] : status_) {
    const bool heard = seen.at != Clock::time_point{};
    json c = {{"name", name}, {"heard", heard}};
    if (heard) {
      const messages::ComponentStatus& s = seen.status;
      const double age = std::chrono::duration<double>(now - seen.at).count();
      c.update({{"silent_s", age},
                {"state", age > 1.0 ? "silent" : messages::ToString(s.state)},
                {"samples", s.samples},
                {"rate_hz", s.rate_hz},
                {"late", s.late},
                {"missed_deadlines", s.missed_deadlines},
                {"sequence_gaps", s.sequence_gaps},
                {"dropped", s.invalid_dropped + s.window_dropped + s.bounds_dropped},
                {"failed_writes", s.failed_writes},
                {"trips", s.trips},
                {"step_time_last_us", s.step_time_last_us},
                {"step_time_max_us", s.step_time_max_us},
                {"last_error", messages::Text(s.last_error)}});
    }
    components.push_back(std::move(c));
  }
  return {{"components", components},
          {"next_k", next_k_},
          {"sample_rate_hz", sample_rate_hz_},
          {"samples_per_s", samples_per_s_locked()}};
}

double ScopeStore::samples_per_s_locked() const {
  if (arrivals_.size() < 2) return 0.0;
  const auto& [t0, k0] = arrivals_.front();
  const auto& [t1, k1] = arrivals_.back();
  const double dt = std::chrono::duration<double>(t1 - t0).count();
  return dt > 0.0 ? static_cast<double>(k1 - k0) / dt : 0.0;
}

json ScopeStore::Signals(uint64_t last, size_t points) const {
  std::lock_guard<std::mutex> lock(mutex_);
  last = std::min<uint64_t>({last, next_k_, ring_.size()});
  points = std::max<size_t>(points, 1);
  const uint64_t every = std::max<uint64_t>(1, (last + points - 1) / points);
  const uint64_t first = next_k_ - last;
  json k = json::array(), r = json::array(), y = json::array(), e = json::array(),
       u = json::array(), resets = json::array(), reset_u = json::array();
  uint64_t resets_in_window = 0;
  for (uint64_t i = first; i < next_k_; ++i) {
    const Row& row = ring_[i % ring_.size()];
    if (row.k != i) continue;  // never arrived (realtime telemetry is best effort)
    if (row.reset) {
      ++resets_in_window;
      if (resets.size() < points) resets.push_back(i), reset_u.push_back(row.u);
    }
    if (i % every != 0) continue;
    k.push_back(i);
    r.push_back(row.r);
    y.push_back(row.y);
    e.push_back(row.e);
    u.push_back(row.u);
  }
  return {{"next_k", next_k_},
          {"every", every},
          {"sample_rate_hz", sample_rate_hz_},
          {"k", k},
          {"r", r},
          {"y", y},
          {"e", e},
          {"u", u},
          {"resets", resets},
          {"reset_u", reset_u},
          {"resets_in_window", resets_in_window}};
}

json ScopeStore::Frequency() const {
  std::lock_guard<std::mutex> lock(mutex_);
  json hz = json::array(), coherence = json::array(), low = json::array(), index = json::array();
  json functions = json::object();
  struct Track {
    const char* name;
    double messages::FrequencyResponse::*re;
    double messages::FrequencyResponse::*im;
  };
  const Track tracks[] = {
      {"s", &messages::FrequencyResponse::s_re, &messages::FrequencyResponse::s_im},
      {"t", &messages::FrequencyResponse::t_re, &messages::FrequencyResponse::t_im},
      {"l", &messages::FrequencyResponse::l_re, &messages::FrequencyResponse::l_im}};
  for (const messages::FrequencyResponse& l : lines_) {
    hz.push_back(l.frequency_hz);
    coherence.push_back(l.coherence);
    low.push_back(!(l.coherence >= kLowCoherence));
    index.push_back(l.index);
  }
  for (const Track& t : tracks) {
    std::vector<std::complex<double>> values;
    for (const messages::FrequencyResponse& l : lines_) values.emplace_back(l.*(t.re), l.*(t.im));
    functions[t.name] = FunctionJson(values);
  }
  return {{"hz", hz},
          {"index", index},
          {"coherence", coherence},
          {"low_coherence", low},
          {"low_coherence_below", kLowCoherence},
          {"functions", functions}};
}

std::vector<messages::ConfigStatus> ScopeStore::Answers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return answers_;
}

uint64_t ScopeStore::next_k() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return next_k_;
}

double ScopeStore::samples_per_s() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return samples_per_s_locked();
}

}  // namespace crest::scope
