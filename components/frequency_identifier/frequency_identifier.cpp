#include "frequency_identifier/frequency_identifier.hpp"

#include <spdlog/spdlog.h>

#include <nlohmann/json.hpp>

#include "io/strict_yaml.hpp"
#include "loop/identification.hpp"

namespace crest::components {

void FrequencyIdentifier::Configure(runtime::ComponentContext& ctx) {
  sample_rate_hz_ = ctx.run().sample_rate_hz;
  samples_ = ctx.run().samples;
  params_ = loop::LoadIdentifierParams(ctx.params_file());
  plan_ = loop::ExcitationPlanFor(params_, sample_rate_hz_, 1);
  excitation_.Set(plan_, sample_rate_hz_);
  plan_out_ = ctx.Publish<messages::ExcitationPlan>("excitation_plan");
  signals_ = ctx.Subscribe<messages::LoopSignals>("loop_signals");
  expected_readers_ = ctx.ExpectedReaders("excitation_plan");
  expected_writers_ = ctx.ExpectedWriters("loop_signals");
  // Transient local: the controller gets the plan whenever it joins.
  plan_out_.Write(plan_);
  raw_ = std::make_unique<loop::RecordWriter>(ctx.run().run_dir / params_.output, sample_rate_hz_);
  nlohmann::json lines = nlohmann::json::array();
  for (const loop::PlanLine& l : loop::PlanLines(excitation_, plan_)) {
    lines.push_back({{"frequency_hz", l.frequency_hz}, {"period_samples", l.period_samples}, {"measure_start_k", l.measure_start_k},
                     {"measure_samples", l.measure_samples}, {"cycles_per_segment", l.cycles_per_segment}});
  }
  const nlohmann::json plan = {{"method", params_.method}, {"plan_id", plan_.plan_id}, {"start_k", plan_.start_k},
                               {"end_k", excitation_.end_k()}, {"amplitude_m", plan_.amplitude_m},
                               {"settle_cycles", plan_.settle_cycles}, {"measure_cycles", plan_.measure_cycles},
                               {"periods", plan_.periods}, {"discard_periods", plan_.discard_periods},
                               {"sample_rate_hz", sample_rate_hz_}, {"lines", lines}};
  io::WriteFileAtomically(ctx.run().run_dir / (std::filesystem::path(params_.output).stem().string() + "_plan.json"),
                          plan.dump(2) + "\n");
  if (samples_ > 0 && excitation_.end_k() > samples_) {
    spdlog::warn("frequency_identifier: the plan needs {} samples, the run has {}: the last lines will be cut",
                 excitation_.end_k(), samples_);
  }
}

bool FrequencyIdentifier::Ready() {
  return plan_out_.matched_readers() >= expected_readers_ && signals_.matched_writers() >= expected_writers_;
}

void FrequencyIdentifier::Poll() {
  messages::LoopSignals b;
  while (signals_.Take(b) == transport::ReadStatus::kNew) {
    for (uint32_t i = 0; i < b.count; ++i) {
      const uint64_t k = b.k + i;
      if (k >= plan_.start_k && k < excitation_.end_k()) {
        raw_->Write({k, b.r[i], b.y[i], b.n[i], b.e[i], b.u[i], b.reset[i] != 0});
      }
      last_k_ = k;
    }
    raw_->Flush();
  }
  const uint64_t end = samples_ > 0 ? std::min<uint64_t>(samples_, excitation_.end_k()) : excitation_.end_k();
  if (!finished_ && last_k_ + 1 >= end) finished_ = true;
}

runtime::Counters FrequencyIdentifier::counters() const {
  runtime::Counters c;
  c.samples = last_k_;
  const auto& s = signals_.stats();
  c.sequence_gaps = s.sequence_gaps;
  c.invalid_dropped = s.invalid_dropped + s.regressions_dropped;
  c.failed_writes = plan_out_.failed_writes();
  return c;
}

}  // namespace crest::components
