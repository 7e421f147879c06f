#pragma once
// frequency_identifier: publishes an excitation plan (stepped sine, multisine or sweep) that the
// controller synthesises in the loop, collects the loop-signal blocks, writes the raw data of the
// excitation window (crest loop-record CSV) and the plan (JSON) to the run folder, and publishes
// each line's S, T, L and coherence on frequency_response as soon as its measurement is complete.

#include <chrono>

#include "crone/identification/estimators.hpp"
#include "frequency_identifier/identifier_core.hpp"
#include "io/record.hpp"
#include "runtime/component.hpp"

namespace crest::components {

class FrequencyIdentifier : public runtime::Component {
 public:
  void Configure(runtime::ComponentContext& ctx) override;
  bool Ready() override;
  void BindTrigger(std::function<void()>) override {}
  runtime::StepStatus Step() noexcept override { return runtime::StepStatus::kNoInput; }
  void Poll() override;
  // The raw record takes its name once whole (Poll commits it when the plan's last sample is in);
  // a run stopped before that leaves it .partial.
  void SafeStop() noexcept override {}
  bool Finished() const override { return finished_; }
  // Also a raw record that could not be written whole (a full disk): the run fails naming it.
  bool Failed() const override { return failed_ || !commit_error_.empty(); }
  std::string last_error() const override {
    return overdrive_.empty() ? commit_error_ : overdrive_;
  }
  runtime::Counters counters() const override;

 private:
  void CommitRaw() noexcept;
  components::IdentifierParams params_;
  messages::ExcitationPlan plan_{};
  crone::Excitation excitation_;
  runtime::RoutedPublisher<messages::ExcitationPlan> plan_out_;
  runtime::RoutedPublisher<messages::FrequencyResponse> response_out_;
  std::vector<crone::PlanLine> lines_;
  std::vector<bool> published_;
  std::vector<crone::LoopSample> window_;  // from the earliest measurement not yet published
  void PublishCompleteLines();
  transport::Subscriber<messages::LoopSignals> signals_;
  std::unique_ptr<io::RecordWriter> raw_;
  int expected_readers_ = 0, expected_writers_ = 0;
  double sample_rate_hz_ = 0.0;
  uint64_t last_k_ = 0, samples_ = 0;
  bool finished_ = false;
  std::string commit_error_;  // why the raw record could not be committed ("": it was, or not yet)
  // The drive came within 5 % of the actuator's limit (params_.drive_limit): the excitation is
  // stopped (a plan of none, plan_id + 1) and this says where.
  std::string overdrive_;
  void StopExcitation(const std::string& why);
  // Failed once the controller has the plan of none (acknowledged), or 0.5 s after it was sent:
  // the process stops at the failure, and its plan must not go down with it.
  bool failed_ = false;
  std::chrono::steady_clock::time_point stopped_at_;
};

}  // namespace crest::components
