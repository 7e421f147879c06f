#include "frequency_identifier/frequency_identifier.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "io/strict_yaml.hpp"

namespace crest::components {

void FrequencyIdentifier::Configure(runtime::ComponentContext& ctx) {
  sample_rate_hz_ = ctx.run().sample_rate_hz;
  samples_ = ctx.run().samples;
  params_ = components::LoadIdentifierParams(ctx.params_file());
  plan_ = components::ExcitationPlanFor(params_, sample_rate_hz_, 1);
  excitation_.Set(plan_, sample_rate_hz_);
  plan_out_ = ctx.Publish<messages::ExcitationPlan>(topics::kExcitationPlan);
  response_out_ = ctx.Publish<messages::FrequencyResponse>(topics::kFrequencyResponse);
  lines_ = crone::PlanLines(excitation_, plan_);
  published_.assign(lines_.size(), false);
  signals_ = ctx.Subscribe<messages::LoopSignals>(topics::kLoopSignals);
  expected_readers_ = ctx.ExpectedReaders(topics::kExcitationPlan);
  expected_writers_ = ctx.ExpectedWriters(topics::kLoopSignals);
  // Transient local: the controller gets the plan whenever it joins.
  plan_out_.Write(plan_);
  // The launcher has refused a run folder holding an earlier run (crest launch --force).
  raw_ =
      std::make_unique<io::RecordWriter>(ctx.run().run_dir / params_.output, sample_rate_hz_, true);
  nlohmann::json lines = nlohmann::json::array();
  for (const crone::PlanLine& l : crone::PlanLines(excitation_, plan_)) {
    lines.push_back({{"frequency_hz", l.frequency_hz},
                     {"period_samples", l.period_samples},
                     {"measure_start_k", l.measure_start_k},
                     {"measure_samples", l.measure_samples},
                     {"cycles_per_segment", l.cycles_per_segment},
                     {"shared", l.shared}});
  }
  const nlohmann::json plan = {{"method", params_.method},
                               {"plan_id", plan_.plan_id},
                               {"start_k", plan_.start_k},
                               {"end_k", excitation_.end_k()},
                               {"amplitude_m", plan_.amplitude_m},
                               {"settle_cycles", plan_.settle_cycles},
                               {"measure_cycles", plan_.measure_cycles},
                               {"periods", plan_.periods},
                               {"discard_periods", plan_.discard_periods},
                               {"sample_rate_hz", sample_rate_hz_},
                               {"lines", lines}};
  io::WriteFileAtomically(
      ctx.run().run_dir / (std::filesystem::path(params_.output).stem().string() + "_plan.json"),
      plan.dump(2) + "\n");
  if (samples_ > 0 && excitation_.end_k() > samples_) {
    spdlog::warn(
        "frequency_identifier: the plan needs {} samples, the run has {}: the last lines will be "
        "cut",
        excitation_.end_k(), samples_);
  }
}

bool FrequencyIdentifier::Ready() {
  return plan_out_.matched_readers() >= expected_readers_ &&
         signals_.matched_writers() >= expected_writers_;
}

void FrequencyIdentifier::Poll() {
  messages::LoopSignals b;
  while (signals_.Take(b) == transport::ReadStatus::kNew) {
    for (uint32_t i = 0; i < b.count; ++i) {
      const uint64_t k = b.k + i;
      if (k >= plan_.start_k && k < excitation_.end_k()) {
        const crone::LoopSample s{k, b.r[i], b.y[i], b.n[i], b.e[i], b.u[i], b.reset[i] != 0};
        raw_->Write(s);
        if (!lines_.empty()) window_.push_back(s);
        if (overdrive_.empty()) {
          if (std::string over = crone::Overdrive(lines_, k, s.u, params_.drive_limit);
              !over.empty())
            StopExcitation(over);
        }
      }
      last_k_ = k;
    }
    raw_->Flush();
    PublishCompleteLines();
  }
  if (!overdrive_.empty() && !failed_) {
    failed_ = plan_out_.Acknowledged() ||
              std::chrono::steady_clock::now() - stopped_at_ > std::chrono::milliseconds(500);
  }
  const uint64_t end =
      samples_ > 0 ? std::min<uint64_t>(samples_, excitation_.end_k()) : excitation_.end_k();
  if (!finished_ && last_k_ + 1 >= end) {
    finished_ = true;
    CommitRaw();
  }
}

void FrequencyIdentifier::StopExcitation(const std::string& why) {
  messages::ExcitationPlan none{};
  // A later sample than the plan it replaces (the topic's samples only go forward), within the run.
  none.k = std::max<uint64_t>(plan_.k + 1, last_k_);
  none.stamp_ns = static_cast<int64_t>(static_cast<double>(none.k) * 1e9 / sample_rate_hz_);
  none.plan_id = plan_.plan_id + 1;
  none.kind = messages::PlanKind::kNone;  // no excitation from the controller's next step on
  plan_out_.Write(none);
  overdrive_ = why + ": the excitation is stopped; lower the amplitude";
  stopped_at_ = std::chrono::steady_clock::now();
  spdlog::error("frequency_identifier: {}", overdrive_);
}

void FrequencyIdentifier::CommitRaw() noexcept {
  try {
    raw_->Commit();
  } catch (const std::exception& e) {
    commit_error_ = e.what();
    spdlog::error("frequency_identifier: {}", commit_error_);
  }
}

void FrequencyIdentifier::PublishCompleteLines() {
  for (size_t i = 0; i < lines_.size(); ++i) {
    const crone::PlanLine& line = lines_[i];
    if (published_[i] || line.measure_start_k + line.measure_samples > last_k_ + 1) continue;
    published_[i] = true;
    std::vector<crone::SteppedSinePoint> points;
    try {
      points = crone::EstimateSteppedSine(window_, {line});
    } catch (const std::exception& e) {
      spdlog::warn("frequency_identifier: line {} ({} Hz) not estimated: {}", i, line.frequency_hz,
                   e.what());
    }
    if (points.empty()) continue;  // not in the window (the run started late): nothing to say
    const crone::SteppedSinePoint& p = points.front();
    messages::FrequencyResponse m{};
    m.k = line.measure_start_k + line.measure_samples - 1;
    m.stamp_ns = static_cast<int64_t>(static_cast<double>(m.k) * 1e9 / sample_rate_hz_);
    m.plan_id = plan_.plan_id;
    m.index = static_cast<uint32_t>(i);
    m.frequency_hz = p.frequency_hz;
    m.s_re = p.S.real(), m.s_im = p.S.imag(), m.t_re = p.T.real(), m.t_im = p.T.imag();
    m.l_re = p.L.real(), m.l_im = p.L.imag();
    m.coherence = std::clamp(p.coherence, 0.0, 1.0);
    for (size_t h = 0; h < 3; ++h)
      // The wire carries finite values: -300 dB stands for none at all.
      m.harmonic_db[h] = std::max(crone::HarmonicDb(p.y_harmonics[h]), -300.0);
    // A line whose y was all zero (below one count) has no finite T: say nothing rather than NaN.
    if (std::isfinite(m.t_re) && std::isfinite(m.t_im) && std::isfinite(m.l_re) &&
        std::isfinite(m.l_im))
      response_out_.Write(m);
  }
  // Keep only what the lines still to come need.
  uint64_t keep_from = UINT64_MAX;
  for (size_t i = 0; i < lines_.size(); ++i)
    if (!published_[i]) keep_from = std::min(keep_from, lines_[i].measure_start_k);
  size_t drop = 0;
  while (drop < window_.size() && window_[drop].k < keep_from) ++drop;
  window_.erase(window_.begin(), window_.begin() + static_cast<std::ptrdiff_t>(drop));
}

runtime::Counters FrequencyIdentifier::counters() const {
  runtime::Counters c;
  c.samples = last_k_;
  const auto& s = signals_.stats();
  c.sequence_gaps = s.sequence_gaps;
  c.invalid_dropped = s.invalid_dropped + s.regressions_dropped;
  c.window_dropped += s.window_dropped;
  c.invalid_dropped += s.foreign_dropped;  // not the deployment's writers
  c.failed_writes = plan_out_.failed_writes();
  return c;
}

}  // namespace crest::components
