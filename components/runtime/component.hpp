#pragma once
// What a crest component implements, and what the runtime gives it.
//
// Lifecycle: Configure (reads parameters, creates endpoints, allocates; may throw) -> Ready (peers
// connected, expected configuration received) -> Start (the clock owner publishes sample 0) and
// Step, called whenever the component's trigger input has data (and in realtime Tick, once per
// period from the host's rate loop) -> SafeStop -> destruction (endpoints and DDS entities
// deleted). Step and Tick are noexcept and allocation-free; Poll runs off the real-time path
// (configuration handling, statuses, telemetry).
//
// Threads (the contract every component is written and tested against):
// - The host thread (the process's main thread) calls Configure, Ready, BindTrigger, IsClockOwner,
//   Start, WantsTicks, TickRateHz, Poll, SafeStop, Finished, counters and last_error, one at a
//   time.
// - The trigger thread calls Step: the middleware's receive thread for a DDS input, the writer's
//   thread for an input on the in-process memory bus (another component's Step or Tick, or the host
//   thread inside Start). Step never runs concurrently with itself, and not at all once
//   BindTrigger({}) has returned.
// - The rate-loop thread (realtime only) calls Tick. Tick never runs concurrently with itself.
// Step and Tick may run at the same time as each other and as any host-thread call: whatever they
// share with Poll, Finished, counters or last_error is an atomic, a lock-free queue
// (runtime/spsc_queue.hpp) or guarded by a mutex that Step and Tick never wait on for long.
//
// Failure: Configure throws (InvalidSpec for bad parameters: the process exits 2 before anything
// runs). A Step that cannot go on returns StepStatus::kFailed, and says why in last_error: the host
// marks the component kFailed, stops the process (every component's SafeStop runs) and exits 1.

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "runtime/deploy.hpp"
#include "runtime/priority.hpp"
#include "transport/bus.hpp"

namespace crest::runtime {

// A component's lifecycle state, as its status reports it.
using ComponentState = messages::ComponentState;

enum class StepStatus {
  kOk,       // input consumed, output written
  kNoInput,  // called with nothing new to take
  kDone,     // the run's last sample is behind it
  kFailed,   // it cannot go on: the process stops and exits 1 (see the contract above)
};

struct Counters {
  uint64_t samples = 0;
  uint64_t late = 0;
  uint64_t missed_deadlines = 0;
  uint64_t sequence_gaps = 0;
  uint64_t invalid_dropped = 0;
  uint64_t failed_writes = 0;   // samples this component's publishers could not send
  uint64_t window_dropped = 0;  // sample index outside the stage clock's window (never applied)
  uint64_t bounds_dropped = 0;  // finite values beyond a physical bound (never clamped silently)
  uint64_t trips = 0;           // watchdog and supervisor trips: the stage latched safe
};

// How this run goes (from the deploy file and the launcher's command line).
struct RunSettings {
  transport::Mode mode = transport::Mode::kLockstep;
  double sample_rate_hz = 20000.0;
  uint64_t samples = 0;            // run length; 0: until stopped
  int latency_budget_samples = 0;  // D: sample k's command drives the stage at tick k + D
  int deadline_periods = 4;        // stage-side: this many missed ticks in a row trip its watchdog
  bool allow_uncertified = false;  // the controller accepts uncertified controllers (logged)
  bool expect_config = false;      // the launcher sends controller configuration before the start
  bool with_launcher = false;      // crest launch records loop signals: wait for it
  std::filesystem::path run_dir = ".";  // where components write their files
};

// Writes to the memory bus, the DDS bus, or both, as the topic's peers require.
template <typename T>
class RoutedPublisher {
 public:
  RoutedPublisher() = default;
  RoutedPublisher(transport::Publisher<T> local, transport::Publisher<T> external)
      : local_(std::move(local)), external_(std::move(external)) {}
  bool Write(const T& m) noexcept {
    bool ok = true;
    if (local_) ok = local_.Write(m) && ok;
    if (external_) ok = external_.Write(m) && ok;
    return ok;
  }
  int matched_readers() const noexcept {
    return (local_ ? local_.matched_readers() : 0) + (external_ ? external_.matched_readers() : 0);
  }
  bool Acknowledged() const noexcept { return local_.Acknowledged() && external_.Acknowledged(); }
  uint64_t failed_writes() const noexcept {
    return local_.failed_writes() + external_.failed_writes();
  }

 private:
  transport::Publisher<T> local_, external_;
};

class ComponentContext {
 public:
  ComponentContext(std::string name, std::filesystem::path params, RunSettings run,
                   const DeploySpec& deploy, const ProcessSpec& process, transport::Bus* local,
                   transport::Bus* external)
      : name_(std::move(name)),
        params_(std::move(params)),
        run_(std::move(run)),
        deploy_(deploy),
        process_(process),
        local_(local),
        external_(external) {}

  const std::string& name() const { return name_; }
  const std::filesystem::path& params_file() const { return params_; }
  const RunSettings& run() const { return run_; }
  const DeploySpec& deploy() const { return deploy_; }
  // How to make a thread that is part of the loop (a driver's sample clock): at the deployment's
  // realtime priority and CPU set (runtime/priority.hpp). May be copied and kept.
  RealtimeThreads realtime_threads() const { return RealtimeThreads(LoopScheduling(deploy_)); }

  // An endpoint of this component: the topic must be among its declared ports (runtime/ports.hpp;
  // otherwise std::logic_error, a programming error). The memory bus carries it to peers in this
  // process, DDS to peers elsewhere.
  template <typename T>
  RoutedPublisher<T> Publish(const std::string& topic) {
    RequireDeclared(topic, true);
    const Route r = RouteOf(deploy_, process_, topic);
    auto external =
        r.external && external_ ? external_->CreatePublisher<T>(topic) : transport::Publisher<T>();
    // Sample streams over DDS are proven before the run, by probes until every reader has heard
    // one (see Publisher::LinkCheck); configuration is TRANSIENT_LOCAL (late joiners get it
    // anyway) and a probe there would replace the value.
    if (external && Probed<T>()) link_checks_.push_back(external.LinkCheck(ExternalReaders(topic)));
    return RoutedPublisher<T>(
        r.local && local_ ? local_->CreatePublisher<T>(topic) : transport::Publisher<T>(),
        std::move(external));
  }
  // From the bus where the topic's writers are (in-process when one is, else DDS).
  template <typename T>
  transport::Subscriber<T> Subscribe(const std::string& topic) {
    RequireDeclared(topic, false);
    const bool external = external_ && !(WriterInProcess(topic) && local_);
    transport::Bus* bus = external ? external_ : local_;
    // A reader's own threads (Fast DDS data-sharing) at the middleware's priority, as the bus's.
    const ScopedPriority middleware(external ? MiddlewarePriority(deploy_) : 0);
    transport::Subscriber<T> s = bus->CreateSubscriber<T>(topic);
    // No sample of this run has an index at or beyond its length: such a sample is dropped and
    // counted before it could make later ones look like regressions.
    if (run_.samples > 0) s.SetIndexEnd(run_.samples);
    // A sample stream from other processes admits only the writers whose link probe it heard
    // before the run (WriterGate::RequireProbes); the host takes those probes (drain).
    const bool probed = external && Probed<T>();
    if (probed) s.gate()->RequireProbes();
    subscriptions_.push_back({topic, s.gate(), s.MatchedWritersCount(), AllowedWriters(topic),
                              probed ? ExpectedWriters(topic) : 0, external,
                              probed ? s.PreRunDrain() : std::function<void()>()});
    return s;
  }

  // How many readers a publication of this component must match before the run starts, and how
  // many writers a subscription must (the launcher counts when it takes part).
  int ExpectedReaders(const std::string& topic) const;
  int ExpectedWriters(const std::string& topic) const;
  // The writers a subscription may have at all: the expected ones, and the launcher's (that of the
  // configuration host, ConfigurationHost) whenever launchers take part.
  int AllowedWriters(const std::string& topic) const;

  // The link checks of this component's DDS sample publications, for the host to run until each
  // returns true before the component counts as ready.
  std::vector<std::function<bool()>> TakeLinkChecks() { return std::move(link_checks_); }

  // This component's subscriptions, for the host: when the component is ready, none may have more
  // writers than the deployment has (another deployment, a stray writer: the run is refused), and
  // each gate is limited to the deployment's writers (WriterGate).
  struct Subscription {
    std::string topic;
    std::shared_ptr<transport::WriterGate> gate;
    std::function<int()> matched_writers;  // valid wherever the subscriber is moved
    int allowed_writers = 0;
    int probing_writers = 0;      // whose probes must be heard before the component is ready
    bool external = false;        // over DDS (else the in-process bus)
    std::function<void()> drain;  // probed: Subscriber::PreRunDrain, else empty
  };
  std::vector<Subscription> TakeSubscriptions() { return std::move(subscriptions_); }

  // This component's declaration (from the deployment's catalog).
  const ComponentDeclaration& declaration() const;

 private:
  // Whether a stream of T between processes is proven by link probes: samples and telemetry.
  template <typename T>
  static constexpr bool Probed() {
    constexpr transport::TopicClass c = transport::MessageTraits<T>::kClass;
    return c == transport::TopicClass::kSamples || c == transport::TopicClass::kTelemetry;
  }
  void RequireDeclared(const std::string& topic, bool publish) const;
  bool WriterInProcess(const std::string& topic) const;
  int ExternalReaders(const std::string& topic) const;  // readers in other processes

  std::string name_;
  std::filesystem::path params_;
  RunSettings run_;
  const DeploySpec& deploy_;
  const ProcessSpec& process_;
  transport::Bus* local_;
  transport::Bus* external_;
  std::vector<std::function<bool()>> link_checks_;
  std::vector<Subscription> subscriptions_;
};

class Component {
 public:
  virtual ~Component() = default;

  // Host thread. Reads parameters, creates endpoints, allocates. Throws InvalidSpec naming the bad
  // value and its file.
  virtual void Configure(ComponentContext& ctx) = 0;
  // Host thread. Every peer connected and any configuration it waits for received.
  virtual bool Ready() = 0;
  // Host thread. The runtime's step function, to be called (on the trigger thread) whenever the
  // trigger input has data; empty to unbind. A component without a trigger ignores it.
  virtual void BindTrigger(std::function<void()> step) = 0;
  // Host thread. The clock owner starts the run (publishes sample 0); others do nothing.
  virtual bool IsClockOwner() const { return false; }
  virtual void Start() {}
  // Trigger thread. Takes every new input and writes the outputs; never allocates, never blocks.
  virtual StepStatus Step() noexcept = 0;
  // Rate-loop thread (realtime). Components that act on the wall clock (the clock owner advancing
  // the stage, the actuator's watchdog) are ticked by the host's rate loop once per period, at the
  // absolute deadlines start + period T (period 1, 2, ...); late_ns is how late this call is. A
  // period the loop woke too late for is still ticked (in a burst), so period indices never skip.
  // Never called in lockstep; noexcept and allocation-free like Step. kFailed (a tripped watchdog,
  // the stage latched safe) fails the component as a Step's kFailed does; other values: carry on.
  virtual bool WantsTicks() const { return false; }
  virtual StepStatus Tick(uint64_t /*period*/, int64_t /*late_ns*/) noexcept {
    return StepStatus::kOk;
  }
  // How often it needs ticking: every period (the clock owner) or less (a watchdog). The host ticks
  // it every round(sample rate / this) periods.
  virtual double TickRateHz(double sample_rate_hz) const { return sample_rate_hz; }
  // Host thread, every 10 ms, off the real-time path: configuration answers, telemetry,
  // bookkeeping.
  virtual void Poll() {}
  // Host thread, after Poll: what Poll found means the component cannot go on (an identifier whose
  // excitation drove the stage to its limit); last_error says why. The host fails it as a Step's
  // kFailed does.
  virtual bool Failed() const { return false; }
  // Host thread, after every trigger is unbound and the rate loop has stopped: outputs to their
  // safe values (the actuator) before the process stops.
  virtual void SafeStop() noexcept {}
  // Host thread, while Step and Tick may run: the run's last sample is done; the counters so far;
  // the last problem worth reporting (empty: none).
  virtual bool Finished() const = 0;
  virtual Counters counters() const = 0;
  virtual std::string last_error() const { return {}; }
};

// Makes a component of a kind (components/registry provides crest's).
using ComponentFactory = std::function<std::unique_ptr<Component>(const std::string& kind)>;

}  // namespace crest::runtime
