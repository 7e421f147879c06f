#pragma once
// encoder_acquisition: encoder counts from a device backend to position in metres (resolution,
// offset, direction) with validity flags. Device sim reads the plant emulator's encoder_counts;
// a hardware driver replaces it (see README.md for the interface). Publishes position.

#include "devices/encoder_device.hpp"
#include "encoder_acquisition/encoder_core.hpp"
#include "runtime/component.hpp"

namespace crest::components {

class EncoderAcquisition : public runtime::Component {
 public:
  void Configure(runtime::ComponentContext& ctx) override;
  bool Ready() override;
  void BindTrigger(std::function<void()> step) override { device_->BindTrigger(std::move(step)); }
  // A device with its own sample clock (the stage's encoder) makes this the deployment's clock
  // owner.
  bool IsClockOwner() const override { return device_->OwnsClock(); }
  void Start() override { device_->Start(); }
  runtime::StepStatus Step() noexcept override;
  bool Finished() const override {
    return samples_ > 0 && done_.load(std::memory_order_acquire) >= samples_;
  }
  runtime::Counters counters() const override;

 private:
  std::unique_ptr<components::EncoderCore> core_;
  std::unique_ptr<EncoderDevice> device_;
  runtime::RoutedPublisher<messages::Position> position_;
  int expected_readers_ = 0;
  uint64_t samples_ = 0;
  std::atomic<uint64_t> done_{0};  // written by Step, read by the host thread
};

}  // namespace crest::components
