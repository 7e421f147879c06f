#pragma once
// plant_emulator: the stage in software. It speaks exactly the hardware side's topics: it
// publishes encoder_counts and takes drive_command. In lockstep it owns the virtual clock: it
// publishes the counts of sample k + 1 only when drive command k has arrived. See README.md.

#include "loop/cores.hpp"
#include "runtime/component.hpp"

namespace crest::components {

class PlantEmulator : public runtime::Component {
 public:
  void Configure(runtime::ComponentContext& ctx) override;
  bool Ready() override;
  void BindTrigger(std::function<void()> step) override { drive_.SetDataCallback(std::move(step)); }
  bool IsClockOwner() const override { return true; }
  void Start() override;
  runtime::StepStatus Step() noexcept override;
  bool Finished() const override { return core_->k() >= samples_; }
  runtime::Counters counters() const override;

 private:
  void PublishCounts() noexcept;

  std::unique_ptr<loop::EmulatorCore> core_;
  runtime::RoutedPublisher<messages::EncoderCounts> counts_;
  transport::Subscriber<messages::DriveCommand> drive_;
  int expected_readers_ = 0, expected_writers_ = 0;
  double sample_time_ns_ = 0.0;
  uint64_t samples_ = 0;
  uint64_t out_of_order_ = 0;
};

}  // namespace crest::components
