#pragma once
// The launcher of one host of a deployment (crest launch): starts the host's processes, joins the
// deployment as a peer (it answers in the start barrier, sends a live controller update, records
// the loop signals, collects answers, frequency responses and every component's status), supervises
// the processes and stops them, and sums the run up.
//
//   Launcher launcher(spec, options, events);
//   launcher.Start();
//   while (launcher.Poll()) sleep 2 ms;     // or RunLaunch(spec, options, events)
//   const LaunchSummary s = launcher.Stop();
//
// A process that dies ends the run as failed (in realtime after options.failure_grace, so that the
// stage-side watchdogs act as they would with nobody watching); the others are stopped (SIGTERM,
// then SIGKILL after 15 s: the actuator's SafeStop drives its safe value), and what was recorded up
// to then is kept. All calls on one thread; events are called on it too.

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "runtime/deploy.hpp"
#include "runtime/status_seal.hpp"
#include "runtime/supervisor.hpp"
#include "transport/bus.hpp"

namespace crest::io {
class RecordWriter;
}

namespace crest::runtime {

struct LaunchOptions {
  std::filesystem::path deploy;    // as the processes are to load it
  std::string host;                // which host of the deploy file (empty: its only one)
  std::string bus;                 // --bus, passed to every process (see OverrideBuses)
  std::string params;              // --params, passed to every process (see OverrideParams)
  double rate_hz = 0.0;            // --rate-hz, passed to every process (see OverrideRate)
  std::filesystem::path security;  // --security, passed to every process (see OverrideSecurity)
  double duration_s = 0.0;         // 0: the deploy file's
  std::filesystem::path record;    // the loop signals as CSV (io/record.hpp); empty: none
  bool allow_uncertified = false;
  bool uncertified = false;  // the controller runs uncertified (allowed): the run is not ok
  std::string certificate;   // what the controller's certificate covers, in words (the summary's)
  // What the checks before the start found that does not stop the run (a priority not permitted,
  // a watchdog shorter than this host needs): printed before the run, kept in the summary.
  std::vector<std::string> warnings;
  std::filesystem::path run_dir = ".";
  bool force = false;  // an existing record is overwritten (else refused before anything starts)
  double timeout_s = 60.0;  // give up after this long without a loop-signal block
  // The run id was given (--run-id, CREST_RUN_ID), not made by this launcher: another launcher
  // may have it, and one for this host already running it refuses this one (Launcher::Start).
  bool run_id_given = false;
  // A live controller update, sent before the start (transient local: the controller has it
  // before its first sample and applies it at config.k). Its process is started --expect-config.
  std::optional<messages::ControllerConfig> config;
  // Realtime: how long the other processes keep running after one died, before they are stopped.
  std::chrono::duration<double> failure_grace{0.0};
  // The crest executable whose `process` command runs each process (default: this one).
  std::filesystem::path executable;
  // Where the processes' stderr goes (appended); empty: inherited.
  std::filesystem::path process_log;
};

// What the front end hears as the run goes (all optional, called from Poll).
struct LaunchEvents {
  std::function<void(const messages::FrequencyResponse&)> response;
  std::function<void(const messages::ConfigStatus&)> answer;
  std::function<void(const std::string& failure)> failure;
  // About once a second: samples recorded so far, of samples, and the seconds left at this rate.
  std::function<void(uint64_t next_k, uint64_t samples, double seconds_left)> progress;
  // Every loop-signal block and component status as it is taken (the live scope's feed).
  std::function<void(const messages::LoopSignals&)> signals;
  std::function<void(const messages::ComponentStatus&)> status;
  // Live controller updates to send during the run: called each Poll until it gives none.
  std::function<std::optional<messages::ControllerConfig>()> outgoing;
};

struct LaunchSummary {
  std::string deploy;
  std::string run_tag;    // the run id's public tag (RunTag): never the id itself, a secret
  std::string partition;  // its DDS partition: the deployment's, then "." and the tag
  transport::Mode mode = transport::Mode::kLockstep;
  uint64_t samples = 0, recorded = 0;
  double wall_s = 0.0;             // the whole launch, start-up included
  double run_s = 0.0;              // first loop-signal block to the last
  double run_samples_per_s = 0.0;  // over run_s (the first block left out)
  std::filesystem::path record;
  std::string certificate;            // what the controller's certificate covers, in words
  std::vector<std::string> warnings;  // LaunchOptions::warnings
  std::vector<ProcessSupervisor::Child> processes;
  // The CPU time of the processes while the loop ran, from the first loop-signal block to the last
  // (start-up, discovery and the stop left out), and the samples recorded over it.
  double running_cpu_s = 0.0;
  uint64_t running_samples = 0;
  // The same, thread by thread (each process's rate loop, middleware threads, main thread), from
  // the first block to the last of the snapshots taken half a second apart, and its samples.
  std::vector<ProcessSupervisor::ThreadCpu> running_threads;
  uint64_t running_threads_samples = 0;
  // The CPU time of every process (user + system, start-up and discovery included).
  double cpu_s() const {
    double sum = 0.0;
    for (const ProcessSupervisor::Child& c : processes) sum += c.cpu_s;
    return sum;
  }
  std::map<std::string, messages::ComponentStatus> components;  // each one's last status
  std::vector<messages::ConfigStatus> config_status;
  std::vector<messages::FrequencyResponse> frequency_response;
  std::string failure;  // empty: ok
  bool ok() const { return failure.empty(); }
};

// kept becomes a component's newest status s, its counters never below what an earlier status said
// (they only grow in a run) and a failure never undone by a later status: a status with lower
// counters or "running" after "failed" is not the component's (issue 35, finding 4: a flood of
// statuses with zero counters hid 200 dropped forged drives, exit 0).
void MergeStatus(messages::ComponentStatus& kept, const messages::ComponentStatus& s);

// Who runs this launcher, "user@host" (at most 31 characters): each update it sends carries it,
// with what sent it, into the controller's log (messages::ControllerConfig::origin).
std::string OperatorName();

// The summary as crest launch --json prints it (and run_dir/launch.json holds it).
nlohmann::json ToJson(const LaunchSummary& summary);

class Launcher {
 public:
  // spec: loaded, overridden and checked (the launcher does not read parameter files). Throws
  // InvalidSpec for an unknown or ambiguous host, or a deployment with no DDS bus to observe.
  Launcher(DeploySpec spec, LaunchOptions options, LaunchEvents events = {});
  ~Launcher();

  // Creates the launcher's endpoints and the record, sends the update, starts the processes.
  void Start();
  // One round of supervision; false once the run is over (finished, failed, interrupted, stalled).
  bool Poll();
  // Ends the run as failed ("interrupted") at the next Poll.
  void Interrupt() { interrupted_ = true; }
  // Collects the identifier's last lines, stops every process still running and sums up.
  LaunchSummary Stop();

  const std::filesystem::path& run_dir() const { return o_.run_dir; }

 private:
  void ClaimRunDir();
  void RefuseASecondLauncherForThisHost();
  void TakeTelemetry();
  bool AllFinished() const;
  std::string NotRunning() const;
  std::string Stalled() const;
  std::string ProcessFailure(const std::string& process, int status) const;

  DeploySpec spec_;
  LaunchOptions o_;
  LaunchEvents events_;
  const HostSpec* host_ = nullptr;
  uint64_t samples_ = 0;
  std::unique_ptr<transport::Bus> bus_;
  transport::Subscriber<messages::LoopSignals> signals_;
  int signal_writers_ = 0;        // the deployment's writers of loop signals (the controller)
  bool signals_limited_ = false;  // the first block came: no other writer is heard from then on
  int stray_signal_writers_ = 0;  // writers heard before it beyond the deployment's
  transport::Subscriber<messages::ComponentStatus> statuses_;
  StatusSeal seal_;  // statuses are taken only from the processes that say them
  transport::Subscriber<messages::ConfigStatus> answers_;
  transport::Subscriber<messages::FrequencyResponse> responses_;
  transport::Publisher<messages::ComponentStatus> status_out_;
  transport::Publisher<messages::ControllerConfig> config_out_;
  std::unique_ptr<io::RecordWriter> record_;
  ProcessSupervisor processes_;
  LaunchSummary summary_;
  bool interrupted_ = false;
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_{}, failed_at_{}, last_progress_{}, last_status_{}, last_print_{};
  Clock::time_point first_block_at_{}, last_block_at_{};
  uint64_t next_k_ = 0, first_block_ = 0, status_k_ = StatusIndexBase();
  double cpu_at_first_block_ = 0.0, cpu_at_last_block_ = 0.0;
  uint64_t recorded_at_last_block_ = 0;
  // Thread snapshots (reading /proc for every thread: half a second apart, not every block).
  std::vector<ProcessSupervisor::ThreadCpu> threads_at_first_block_, threads_at_last_;
  uint64_t recorded_at_threads_ = 0;
  Clock::time_point threads_at_{};
  bool stopping_ = false;  // the processes are being stopped: blocks still taken, CPU no longer
};

// Start, Poll until over (2 ms apart), Stop; SIGINT and SIGTERM interrupt the run meanwhile.
LaunchSummary RunLaunch(DeploySpec spec, LaunchOptions options, LaunchEvents events = {});

}  // namespace crest::runtime
