#pragma once
// reset_controller: the discretised CRONE reset controller of a controller file made by
// crest design (or designed at start-up from a design config). Position in, control effort out;
// the excitation of an identifier's plan is added at the sensor (the controller sees y + n); loop
// signals stream in blocks. Live updates (new gamma and p, or a whole controller file) are
// accepted only when certified, applied at the sample boundary they name (states carried over),
// and answered with a config status. An uncertified controller is refused unless the component
// runs with allow_uncertified (then a warning says so). See README.md.

#include <deque>
#include <future>
#include <map>
#include <mutex>

#include "reset_controller/controller_core.hpp"
#include "runtime/component.hpp"
#include "runtime/spsc_queue.hpp"

namespace crest::components {

class ResetController : public runtime::Component {
 public:
  void Configure(runtime::ComponentContext& ctx) override;
  bool Ready() override;
  void BindTrigger(std::function<void()> step) override {
    position_.SetDataCallback(std::move(step));
  }
  runtime::StepStatus Step() noexcept override;
  void Poll() override;
  // The last, partial block of loop signals goes out too (Poll publishes it after).
  void SafeStop() noexcept override;
  bool Finished() const override;
  runtime::Counters counters() const override;
  std::string last_error() const override;

 private:
  void HandleConfig(const messages::ControllerConfig& config);
  // A new gamma and p is certified on a thread of its own (about 0.4 s of SDP here), so that Poll
  // goes on publishing the loop's telemetry and status meanwhile; Poll schedules it once decided.
  // One at a time, in order: configurations that arrive meanwhile wait.
  void FinishCertifying();
  void Answer(uint32_t config_id, bool accepted, uint64_t applied_at_k, const std::string& reason);
  void FlushBlock() noexcept;

  components::ControllerParams params_;
  std::unique_ptr<components::ControllerCore> core_;
  transport::Subscriber<messages::Position> position_;
  transport::Subscriber<messages::ExcitationPlan> plan_;
  transport::Subscriber<messages::ControllerConfig> config_;
  runtime::RoutedPublisher<messages::ControlEffort> effort_;
  runtime::RoutedPublisher<messages::LoopSignals> signals_;
  runtime::RoutedPublisher<messages::ConfigStatus> status_;
  runtime::RunSettings run_;
  int expected_effort_readers_ = 0, expected_signal_readers_ = 0, expected_position_writers_ = 0;
  bool plan_received_ = false, config_received_ = false, wait_for_plan_ = false,
       plan_ignored_ = false;
  std::optional<messages::ExcitationPlan> waiting_plan_;
  // The block being filled on the stepping thread, and finished blocks for Poll to publish.
  messages::LoopSignals block_{};
  std::unique_ptr<runtime::SpscQueue<messages::LoopSignals>> blocks_;
  std::atomic<uint64_t> done_{0};
  // A position without its valid flag stops the loop: no command is computed from it or after it.
  // The supervisor's trip: why, at which sample, with which value (written once, by Step).
  enum class Trip : uint8_t { kNone, kInvalid, kTravel, kNonFinite };
  std::atomic<bool> stopped_{false};
  std::atomic<Trip> trip_{Trip::kNone};
  std::atomic<uint64_t> invalid_at_k_{0};
  std::atomic<double> trip_value_{0.0};
  bool Supervise(const messages::Position& p, double u) noexcept;
  uint64_t telemetry_direct_ = 0;
  uint32_t pending_config_id_ = 0;
  struct Certifying {
    messages::ControllerConfig config;
    std::future<components::UpdateDecision> decision;
  };
  std::optional<Certifying> certifying_;
  int config_writers_ = 0;    // the launchers, whose update or probe is heard before the start
  double drive_limit_ = 0.0;  // the actuator's limit (0: no actuator in the deployment)
  std::map<uint32_t, std::string> origins_;  // who sent each configuration (Poll's thread)
  std::deque<messages::ControllerConfig> waiting_configs_;
  mutable std::mutex error_mutex_;
  std::string last_error_;
};

}  // namespace crest::components
