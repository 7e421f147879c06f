#include "encoder_acquisition/encoder_acquisition.hpp"

namespace crest::components {

void EncoderAcquisition::Configure(runtime::ComponentContext& ctx) {
  core_ = std::make_unique<loop::EncoderCore>(loop::LoadEncoderParams(ctx.params_file()));
  counts_ = ctx.Subscribe<messages::EncoderCounts>("encoder_counts");
  position_ = ctx.Publish<messages::Position>("position");
  expected_readers_ = ctx.ExpectedReaders("position");
  expected_writers_ = ctx.ExpectedWriters("encoder_counts");
  samples_ = ctx.run().samples;
}

bool EncoderAcquisition::Ready() {
  return position_.matched_readers() >= expected_readers_ && counts_.matched_writers() >= expected_writers_;
}

runtime::StepStatus EncoderAcquisition::Step() noexcept {
  messages::EncoderCounts c;
  runtime::StepStatus status = runtime::StepStatus::kNoInput;
  while (counts_.Take(c) == transport::ReadStatus::kNew) {
    messages::Position p;
    p.k = c.k;
    p.stamp_ns = c.stamp_ns;
    p.position_m = core_->Position(c.counts);
    p.flags = c.flags & messages::kFlagValid;
    position_.Write(p);
    done_ = c.k + 1;
    status = runtime::StepStatus::kOk;
  }
  return status;
}

runtime::Counters EncoderAcquisition::counters() const {
  runtime::Counters c;
  c.samples = done_;
  const auto& s = counts_.stats();
  c.sequence_gaps = s.sequence_gaps;
  c.invalid_dropped = s.invalid_dropped + s.regressions_dropped;
  c.missed_deadlines = s.deadline_missed;
  c.failed_writes = position_.failed_writes();
  return c;
}

}  // namespace crest::components
