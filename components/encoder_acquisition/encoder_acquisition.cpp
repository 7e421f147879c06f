#include "encoder_acquisition/encoder_acquisition.hpp"

namespace crest::components {
void EncoderAcquisition::Configure(runtime::ComponentContext& ctx) {
  const components::EncoderParams params = components::LoadEncoderParams(ctx.params_file());
  core_ = std::make_unique<components::EncoderCore>(params);
  device_ = CreateEncoderDevice(params, ctx.params_file());
  device_->Open(ctx, params);
  position_ = ctx.Publish<messages::Position>(topics::kPosition);
  expected_readers_ = ctx.ExpectedReaders(topics::kPosition);
  samples_ = ctx.run().samples;
}

bool EncoderAcquisition::Ready() {
  return position_.matched_readers() >= expected_readers_ && device_->Ready();
}

runtime::StepStatus EncoderAcquisition::Step() noexcept {
  EncoderSample c;
  runtime::StepStatus status = runtime::StepStatus::kNoInput;
  while (device_->Read(c)) {
    messages::Position p;
    p.k = c.k;
    p.stamp_ns = c.stamp_ns;
    p.position_m = core_->Position(c.counts);
    if (c.flags.has(messages::EncoderFlag::kValid)) p.flags = messages::PositionFlag::kValid;
    position_.Write(p);
    done_.store(c.k + 1, std::memory_order_release);
    status = runtime::StepStatus::kOk;
  }
  return status;
}

runtime::Counters EncoderAcquisition::counters() const {
  runtime::Counters c = device_ ? device_->counters() : runtime::Counters{};
  c.samples = done_.load(std::memory_order_acquire);
  c.failed_writes += position_.failed_writes();
  return c;
}

}  // namespace crest::components
