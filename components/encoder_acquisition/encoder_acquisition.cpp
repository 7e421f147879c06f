#include "encoder_acquisition/encoder_acquisition.hpp"

#include "runtime/device_registry.hpp"

namespace crest::components {
namespace {

// The plant emulator's counts over the bus.
class SimEncoder : public EncoderDevice {
 public:
  void Open(runtime::ComponentContext& ctx, const components::EncoderParams&) override {
    counts_ = ctx.Subscribe<messages::EncoderCounts>(topics::kEncoderCounts);
    expected_writers_ = ctx.ExpectedWriters(topics::kEncoderCounts);
  }
  bool Ready() override { return counts_.matched_writers() >= expected_writers_; }
  void BindTrigger(std::function<void()> step) override { counts_.SetDataCallback(std::move(step)); }
  bool Read(EncoderSample& out) noexcept override {
    messages::EncoderCounts c;
    if (counts_.Take(c) != transport::ReadStatus::kNew) return false;
    out = {c.k, c.stamp_ns, c.counts, c.flags};
    return true;
  }
  runtime::Counters counters() const override {
    runtime::Counters c;
    const auto& s = counts_.stats();
    c.sequence_gaps = s.sequence_gaps;
    c.invalid_dropped = s.invalid_dropped + s.regressions_dropped;
    c.missed_deadlines = s.deadline_missed;
    return c;
  }

 private:
  transport::Subscriber<messages::EncoderCounts> counts_;
  int expected_writers_ = 0;
};

runtime::DeviceRegistry<EncoderDevice>& Devices() {
  static runtime::DeviceRegistry<EncoderDevice> r("encoder device", {{"sim", [] { return std::make_unique<SimEncoder>(); }}});
  return r;
}

}  // namespace

std::unique_ptr<EncoderDevice> CreateEncoderDevice(const std::string& name) { return Devices().Create(name); }
void RegisterEncoderDevice(const std::string& name, EncoderDeviceFactory factory) {
  Devices().Register(name, std::move(factory));
}
std::vector<std::string> EncoderDeviceNames() { return Devices().Names(); }

void EncoderAcquisition::Configure(runtime::ComponentContext& ctx) {
  const components::EncoderParams params = components::LoadEncoderParams(ctx.params_file());
  core_ = std::make_unique<components::EncoderCore>(params);
  try {
    device_ = CreateEncoderDevice(params.device);
  } catch (const InvalidSpec& e) {
    throw InvalidSpec(ctx.params_file().string() + ": device: " + e.what());
  }
  device_->Open(ctx, params);
  position_ = ctx.Publish<messages::Position>(topics::kPosition);
  expected_readers_ = ctx.ExpectedReaders(topics::kPosition);
  samples_ = ctx.run().samples;
}

bool EncoderAcquisition::Ready() { return position_.matched_readers() >= expected_readers_ && device_->Ready(); }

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
