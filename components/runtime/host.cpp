#include "runtime/host.hpp"

#include <pthread.h>
#include <signal.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "runtime/component.hpp"
#include "runtime/deployment_digest.hpp"
#include "runtime/host_check.hpp"
#include "runtime/latency_histogram.hpp"
#include "runtime/priority.hpp"
#include "runtime/rate_loop.hpp"
#include "runtime/status_seal.hpp"

namespace crest::runtime {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};  // the one that stopped it (SIGHUP: its launcher died)
void OnStop(int signal) {
  g_signal = signal;
  g_stop = true;
}

struct Hosted {
  std::string name;
  std::unique_ptr<Component> component;
  // Step, on its trigger's thread; Tick, on the rate loop's.
  std::unique_ptr<StepStats> stats = std::make_unique<StepStats>();
  std::unique_ptr<StepStats> tick_stats = std::make_unique<StepStats>();
  // What status reports as the step: the rate loop's ticks for a component that is only ticked
  // (the realtime emulator), else its triggered steps.
  // (The atomics only: the histograms belong to their writers until the run has stopped.)
  const StepStats& reported() const {
    return stats->max_ns.load() == 0 && tick_stats->max_ns.load() > 0 ? *tick_stats : *stats;
  }
  ComponentState state = ComponentState::kConfigured;
  // Why it failed when that came from outside it (a lost host, a failed peer, its launcher's
  // death): its status says this instead of the component's own last error.
  std::string failed_because;
  uint64_t last_samples = 0;  // at the previous status: the rate is samples per second
  // Run on the host thread from configuration until the trigger is bound: the component is ready
  // once every check is true and every probed subscription heard each of its writers' probes.
  std::vector<std::function<bool()>> link_checks;
  std::vector<ComponentContext::Subscription> subscriptions;
  // Probes out (see Publisher::LinkCheck) and in; true when every link is proven.
  bool LinksProven() {
    bool proven = true;
    for (std::function<bool()>& check : link_checks) proven = check() && proven;
    for (ComponentContext::Subscription& s : subscriptions) {
      if (!s.drain) continue;
      s.drain();
      proven = proven && s.gate->heard() >= s.probing_writers;
    }
    return proven;
  }
};

messages::ComponentStatus Status(const Hosted& h, double period_s, uint64_t k) {
  messages::ComponentStatus s{};
  s.k = k;
  s.stamp_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
  messages::SetText(s.name, h.name);
  s.state = h.state;
  const Counters c = h.component->counters();
  s.samples = c.samples;
  s.late = c.late;
  s.missed_deadlines = c.missed_deadlines + h.tick_stats->missed_periods.load();
  s.sequence_gaps = c.sequence_gaps;
  s.invalid_dropped = c.invalid_dropped;
  s.failed_writes = c.failed_writes;
  s.window_dropped = c.window_dropped;
  s.bounds_dropped = c.bounds_dropped;
  s.trips = c.trips;
  s.rate_hz = period_s > 0.0 && c.samples >= h.last_samples
                  ? static_cast<double>(c.samples - h.last_samples) / period_s
                  : 0.0;
  s.step_time_last_us = static_cast<double>(h.reported().last_ns.load()) / 1e3;
  s.step_time_max_us = static_cast<double>(h.reported().max_ns.load()) / 1e3;
  messages::SetText(s.last_error, h.component->last_error());
  return s;
}

// One process of a deployment from its configuration to its stop, phase by phase (Run).
class ProcessHost {
 public:
  ProcessHost(const ProcessOptions& o, const Catalog& catalog, const ComponentFactory& factory)
      : o_(o), catalog_(catalog), factory_(factory) {}
  ~ProcessHost() { Release(); }

  int Run() {
    if (const int rc = Configure(); rc != 0) return rc;
    if (!AwaitTheDeployment()) return g_stop ? 0 : 1;
    LockMemory();
    BindTriggers();
    PublishStatus(true);  // running: the clock owner waits for it
    if (!StartClock()) {
      Stop();
      return 1;
    }
    StartRateLoop();
    const int exit_code = RunUntilDone();
    Stop();
    if (exit_code == 0 && failed_at_stop_) return 1;
    return exit_code;
  }

 private:
  // The deploy file, the buses and the components. 2 for bad configuration, 3 for a controller
  // that is not certified (or whose certificate does not verify), 1 for another failure.
  int Configure() {
    spdlog::drop("crest:" + o_.process);  // a process hosted twice (tests) gets a fresh logger
    log_ = spdlog::stderr_logger_mt("crest:" + o_.process);
    log_->set_pattern("[%H:%M:%S.%e] [%n] %l: %v");
    // Components log through the default logger: to stderr as well, never into the stdout of a
    // launcher printing JSON.
    spdlog::set_default_logger(log_);
    InstallStopHandlers();
    if (!o_.with_launcher) {
      if (const std::string earlier = ClaimRunDir(); !earlier.empty()) {
        log_->error("{}", earlier);  // (no failure file: the folder is the earlier run's)
        return 2;
      }
    }
    try {
      LoadSettings();
      // The buses' threads at the middleware's priority (a realtime deployment's components step
      // on them); the readers' are raised as each is created (ComponentContext::Subscribe).
      {
        const int priority = MiddlewarePriority(deploy_);
        const ScopedPriority middleware(priority);
        if (middleware.raised()) log_->info("middleware threads: SCHED_FIFO priority {}", priority);
        CreateBuses();
      }
      for (const std::string& kind : process_->components) {
        Hosted h;
        h.name = kind;
        h.component = factory_(kind);
        ComponentContext ctx(kind, deploy_.params.at(kind), run_, deploy_, *process_, local_.get(),
                             external_.get());
        h.component->Configure(ctx);
        h.link_checks = ctx.TakeLinkChecks();
        h.subscriptions = ctx.TakeSubscriptions();
        hosted_.push_back(std::move(h));
      }
    } catch (const InvalidSpec& e) {
      return ConfigurationFailed(e.what(), 2);
    } catch (const NotCertified& e) {  // a controller that may not run: nothing ran
      return ConfigurationFailed(e.what(), 3);
    } catch (const std::exception& e) {
      return ConfigurationFailed(e.what(), 1);
    }
    std::string kinds;
    for (const auto& h : hosted_) kinds += (kinds.empty() ? "" : ", ") + h.name;
    log_->info("configured {} ({}), {} bus, domain {}, {} samples at {} Hz, {}", process_->name,
               kinds, process_->bus, deploy_.domain_id, run_.samples, run_.sample_rate_hz,
               std::string(transport::ToString(deploy_.mode)));
    // Health of every component of this process, and of everyone else (for the start barrier).
    // A memory-bus process has no DDS bus: its components only see each other (and its status
    // stays inside, where no launcher can read it).
    transport::Bus& status_bus = external_ ? *external_ : *local_;
    status_out_ = status_bus.CreatePublisher<messages::ComponentStatus>();
    status_in_ = status_bus.CreateSubscriber<messages::ComponentStatus>();
    seal_ = StatusSeal(deploy_);
    if (deploy_.run_id.empty() && external_)
      log_->warn(
          "no run id (--run-id or {}): statuses are sealed under an empty id, which any "
          "participant on the domain can forge (crest launch gives its processes one)",
          kRunIdVariable);
    ready_deadline_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(o_.ready_timeout_s));
    return 0;
  }

  // A process started without a launcher (a systemd unit, by hand) claims its run folder as a
  // launcher does (launch.json): "" once claimed, else why the folder is refused. A second start
  // into it would rewrite the first's records (issue 37, item 6: a unit's second start silently
  // overwrote identifier_raw.csv).
  std::string ClaimRunDir() const {
    std::error_code ec;
    std::filesystem::create_directories(o_.run_dir, ec);
    const std::filesystem::path claim = o_.run_dir / ("process-" + o_.process + ".json");
    for (const std::filesystem::path& earlier : {claim, o_.run_dir / "launch.json"})
      if (std::filesystem::exists(earlier, ec))
        return "--run-dir " + o_.run_dir.string() + " holds an earlier run (" +
               earlier.filename().string() +
               "); it is kept: give each start a folder of its own (the systemd units do)";
    try {
      return io::CreateNewFile(
                 claim,
                 nlohmann::json{{"process", o_.process}, {"deploy", o_.deploy.string()}}.dump() +
                     "\n")
                 ? ""
                 : "--run-dir " + o_.run_dir.string() +
                       " was claimed by another start of process " + o_.process;
    } catch (const InvalidSpec& e) {
      return e.what();
    }
  }

  // Why the process could not be configured: logged, and kept in the run folder for the launcher's
  // summary (ProcessFailureFile), so that the cause, not only an exit status, is what it reports.
  int ConfigurationFailed(const std::string& why, int exit_code) {
    log_->error("{}", why);
    std::error_code ec;
    std::filesystem::create_directories(o_.run_dir, ec);
    std::ofstream(ProcessFailureFile(o_.run_dir, o_.process)) << why << "\n";
    return exit_code;
  }

  void LoadSettings() {
    deploy_ = LoadDeploy(o_.deploy, catalog_);
    OverrideBuses(deploy_, o_.bus);
    OverrideParams(deploy_, o_.params);
    OverrideRate(deploy_, o_.rate_hz);
    OverrideSecurity(deploy_, o_.security);
    if (o_.domain >= 0) deploy_.domain_id = o_.domain;
    deploy_.run_id = o_.run_id;
    CheckRunnable(deploy_);
    CheckSecurable(deploy_);
    for (const HostSpec& h : deploy_.hosts)
      for (const ProcessSpec& p : h.processes)
        if (p.name == o_.process) process_ = &p, host_ = &h;
    if (!process_)
      throw InvalidSpec(o_.deploy.string() + ": no process named '" + o_.process + "'");
    run_.mode = deploy_.mode;
    run_.sample_rate_hz = deploy_.sample_rate_hz;
    run_.samples = deploy_.Samples(o_.duration_s > 0.0 ? o_.duration_s : deploy_.duration_s);
    run_.latency_budget_samples = deploy_.latency_budget_samples;
    run_.deadline_periods = deploy_.deadline_periods;
    run_.allow_uncertified = o_.allow_uncertified;
    run_.expect_config = o_.expect_config;
    run_.with_launcher = o_.with_launcher;
    run_.run_dir = o_.run_dir;
    digest_ = DigestDeployment(deploy_, run_.samples, run_.allow_uncertified);
  }

  void CreateBuses() {
    transport::BusOptions bus =
        BusOptionsFor(deploy_, *host_, "crest:" + process_->name, process_->name);
    if (process_->bus != "memory") {
      bus.backend = process_->bus;
      external_ = transport::Bus::Create(bus);
    }
    if (process_->components.size() > 1 || process_->bus == "memory") {
      transport::BusOptions m = bus;
      m.backend = "memory";
      m.partition = "process:" + process_->name;
      local_ = transport::Bus::Create(m);
    }
  }

  void PublishStatus(bool force) {
    const auto now = Clock::now();
    const double period = std::chrono::duration<double>(now - last_status_).count();
    if (!force && period < 0.1) return;
    for (Hosted& h : hosted_) {
      messages::ComponentStatus status = Status(h, period, ++status_k_);
      PutEntry(digest_, status_k_, status);
      status.launched = o_.with_launcher;
      if (h.state == ComponentState::kFailed && !h.failed_because.empty())
        messages::SetText(status.last_error, h.failed_because);
      seal_.Seal(status, process_->name);
      status_out_.Write(status);
      h.last_samples = h.component->counters().samples;
    }
    last_status_ = now;
  }

  void CollectStatus() {
    messages::ComponentStatus s;
    while (status_in_.Take(s) == transport::ReadStatus::kNew) {
      // Only what a component's own process says counts (a forged "running" for a host that is
      // not there started the clock: issue 35, finding 3).
      if (seal_.Admit(s)) {
        if (s.deployment != Digest{} && seal_.last_speaker() != process_->name) {
          PeerDigest& peer = peer_digests_[seal_.last_speaker()];
          TakeEntry(s, peer);
          if (peer.whole != digest_.whole && first_other_digest_ == Clock::time_point{})
            first_other_digest_ = Clock::now();
        }
        // A launcher's by its host (launcher@stage): each host's has its own recorder to link.
        seen_[messages::Text(s.name) == "launcher" ? seal_.last_speaker()
                                                   : messages::Text(s.name)] = s.state;
        if (s.state >= ComponentState::kRunning) peer_ran_.insert(messages::Text(s.name));
        if (s.launched) launched_.insert(messages::Text(s.name));
        peer_errors_[messages::Text(s.name)] = messages::Text(s.last_error);
        heard_from_[seal_.last_speaker()] = Clock::now();
      } else if (seal_.refused() == 1 || Clock::now() - refusal_noted_ > 1s) {
        log_->warn(
            "{} component statuses not sealed by the process they name were dropped (claiming "
            "{}): another participant on domain {} partition {} writes statuses",
            seal_.refused(), Joined(seal_.refused_names()), deploy_.domain_id,
            deploy_.DdsPartition());
        refusal_noted_ = Clock::now();
      }
    }
    for (const Hosted& h : hosted_) seen_[h.name] = h.state;
  }

  // A ready component's subscriptions have the deployment's writers and no more, matched or heard
  // (else another deployment or a stray writer is on this domain and partition: false, nothing
  // starts); from now on each takes samples from those writers only. Checked at every poll until
  // the trigger is bound (AwaitTheDeployment).
  bool OnlyTheDeploymentsWriters(Hosted& h) {
    for (const ComponentContext::Subscription& s : h.subscriptions) {
      const int writers = std::max(s.matched_writers(), s.gate->heard());
      if (s.external && writers > s.allowed_writers) {
        log_->error(
            "{}: topic {} has {} writers on domain {} partition {}, the deployment has {}: another "
            "deployment (or a stray writer) is using them; nothing was started (give each "
            "deployment its own domain_id or partition)",
            h.name, s.topic, writers, deploy_.domain_id, deploy_.DdsPartition(), s.allowed_writers);
        return false;
      }
      s.gate->Limit(s.allowed_writers);
    }
    return true;
  }

  // Until every component of the deployment is ready. A component here is once its peers are
  // connected, its links proven and the probes of each of its writers heard; meanwhile its probes
  // go out (again and again on best-effort links: a reader there is ready only once it heard
  // one, see Publisher::LinkCheck) and the probes coming in are taken, until every component
  // everywhere is ready. Then no link needs a probe any more and the triggers may be bound (the
  // clock owner starts only once every component's is). The writers are checked at every poll:
  // a stray writer discovered a little later still refuses the run. False: stopped, a stray
  // writer, or the peers never came.
  bool AwaitTheDeployment() {
    bool said_ready = false, said_configured = false;
    for (;;) {
      bool here = true, changed = false;
      for (Hosted& h : hosted_) {
        h.component->Poll();
        const bool proven = h.LinksProven();
        if (h.state == ComponentState::kConfigured && h.component->Ready() && proven) {
          h.state = ComponentState::kReady;
          changed = true;
        }
        if (h.state == ComponentState::kReady && !OnlyTheDeploymentsWriters(h)) return false;
        here = here && h.state == ComponentState::kReady;
      }
      if (here && !said_ready) {
        log_->info("ready");
        said_ready = true;
      }
      PublishStatus(changed || !said_configured);  // the first at once: peers learn of it
      said_configured = true;
      CollectStatus();
      // Every peer heard so far runs this deployment, or the start is refused (once what differs
      // is known, or after kDigestWait: the entries come one a status).
      // A QoS conflict the middleware reported: refused too, naming the file when the peer's
      // digest says which (it may: the conflict may be on one direction only) within kDigestWait.
      const std::string other = AnotherDeployment(false), conflicts = QosConflicts();
      if (!conflicts.empty() && first_conflict_ == Clock::time_point{})
        first_conflict_ = Clock::now();
      if (!other.empty() || (!conflicts.empty() && Clock::now() - first_conflict_ >= kDigestWait)) {
        ConfigurationFailed("refusing to start: " + other +
                                (other.empty() || conflicts.empty() ? "" : "; ") + conflicts,
                            1);
        SayEveryEntry();
        return false;
      }
      if (const std::string going = UnderWay(); !going.empty()) {
        ConfigurationFailed("refusing to start: " + going, 1);
        return false;
      }
      const std::vector<std::string> missing = NotYet(ComponentState::kReady);
      if (missing.empty() && conflicts.empty() && AnotherDeployment(true).empty()) return true;
      if (g_stop) return false;
      if (Clock::now() > next_wait_note_) {  // every few seconds: who, and where
        log_->info("waiting for {} to report ready", Where(missing));
        next_wait_note_ = Clock::now() + 5s;
      }
      if (Clock::now() > ready_deadline_) {
        for (const Hosted& h : hosted_)
          if (h.state != ComponentState::kReady)
            log_->error("{} never became ready (its peers did not connect): {}", h.name,
                        h.component->last_error());
        if (here) log_->error("{} never reported ready", Joined(missing));
        return false;
      }
      std::this_thread::sleep_for(10ms);
    }
  }

  // Realtime: memory locked now that every DDS entity exists (it takes tens of ms: before the
  // clock).
  void LockMemory() {
    if (deploy_.mode != transport::Mode::kRealtime || !deploy_.realtime.lock_memory) return;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      log_->warn(
          "mlockall not permitted ({}): memory is not locked, page faults may delay the loop",
          std::strerror(errno));
    } else {
      log_->info("memory locked (mlockall)");
    }
  }

  void BindTriggers() {
    for (Hosted& h : hosted_) {
      Component* c = h.component.get();
      StepStats* stats = h.stats.get();
      h.component->BindTrigger([c, stats] {
        const int64_t t0 = MonotonicNs();
        const StepStatus status = c->Step();
        stats->Record(MonotonicNs() - t0);
        // Acted on by the host thread (RunUntilDone): the component fails, the process exits 1.
        if (status == StepStatus::kFailed) stats->failed.store(true, std::memory_order_release);
      });
      h.state = ComponentState::kRunning;
    }
  }

  // The deployment's components that have not reported `state` yet (and the launcher, if it takes
  // part, that has not reported ready), "" when none.
  std::vector<std::string> NotYet(ComponentState state) {
    std::map<std::string, ComponentState> expected;
    for (const std::string& c : deploy_.Components()) expected[c] = state;
    // This process's launcher, and that of every host whose processes say a launcher started them
    // (each records there too): a launcher says ready once its recorder heard the probe of every
    // writer of loop signals, and the probes go on until every process here passes this barrier.
    // (A launcher merely heard is not enough: secured, a far one was heard by some processes and
    // not by the controller, which stopped probing, and the far recorder never became ready.)
    if (o_.with_launcher) expected[LauncherProcess(host_->name)] = ComponentState::kReady;
    for (const std::string& c : launched_) {
      const HostSpec* there = nullptr;
      if (deploy_.ProcessOf(c, &there) != nullptr)
        expected[LauncherProcess(there->name)] = ComponentState::kReady;
    }
    std::vector<std::string> missing;
    for (const auto& [name, at_least] : expected)
      if (!seen_.count(name) || seen_[name] < at_least) missing.push_back(name);
    return missing;
  }

  // The clock owner starts the run once every component of the deployment is running (its trigger
  // bound, its probes over) and the launcher ready: no sample is written before every reader
  // takes it. False when they never came.
  bool StartClock() {
    for (Hosted& h : hosted_) {
      if (!h.component->IsClockOwner()) continue;
      auto next_note = Clock::now() + 1s;
      for (;;) {
        CollectStatus();
        PublishStatus(false);
        const std::vector<std::string> missing = NotYet(ComponentState::kRunning);
        if (missing.empty() || g_stop) break;
        if (Clock::now() > next_note) {
          log_->info("waiting for {} to report running", Where(missing));
          next_note += 1s;
        }
        if (Clock::now() > ready_deadline_) {
          log_->error("{} never reported running", Joined(missing));
          return false;
        }
        std::this_thread::sleep_for(10ms);
      }
      if (!g_stop) {
        log_->info("all components ready: starting the clock");
        h.component->Start();
      }
    }
    return true;
  }

  // Realtime: the rate loop starts right after the clock (a gap here is a gap in the stage's time).
  // It runs at the fastest rate any component needs, each ticked at its own (a watchdog needs no
  // 20 kHz wake-ups: each one is a context switch on the cores the loop needs).
  void StartRateLoop() {
    if (deploy_.mode != transport::Mode::kRealtime) return;
    const double fs = run_.sample_rate_hz;
    double loop_rate = 0.0;
    for (Hosted& h : hosted_)
      if (h.component->WantsTicks())
        loop_rate = std::max(loop_rate, std::min(fs, h.component->TickRateHz(fs)));
    std::vector<RateLoop::Ticked> ticked;
    for (Hosted& h : hosted_) {
      if (!h.component->WantsTicks()) continue;
      const double rate = std::min(loop_rate, h.component->TickRateHz(fs));
      ticked.push_back({h.component.get(), h.tick_stats.get(),
                        static_cast<uint64_t>(std::max(1.0, std::round(loop_rate / rate)))});
    }
    if (ticked.empty() || g_stop) return;
    // What else the host gives the rate loop, said by each process that runs one; a missing one
    // is a warning (the priority and the memory lock say their own).
    for (const HostFinding& f : CheckRealtimeHost()) {
      if (f.ok)
        log_->info("realtime host: {}", f.text);
      else
        log_->warn("realtime host: {}", f.text);
    }
    rate_loop_ = std::make_unique<RateLoop>(std::move(ticked), loop_rate, LoopScheduling(deploy_),
                                            deploy_.realtime.spin_us, *log_);
  }

  // Polls until stopped, every component finished (with exit_when_finished) or one failed (1).
  int RunUntilDone() {
    int exit_code = 0;
    for (const HostSpec& h : deploy_.hosts)  // every peer counts as heard at the start
      for (const ProcessSpec& p : h.processes) heard_from_[p.name] = Clock::now();
    while (!g_stop) {
      CollectStatus();
      if (std::string why = PeerFailure();
          !why.empty() || !(why = AnotherDeployment(true)).empty()) {
        for (Hosted& h : hosted_)
          if (h.state == ComponentState::kRunning)
            h.state = ComponentState::kFailed, h.failed_because = why;
        log_->error("{}; stopping the process", why);
        PublishStatus(true);
        return 1;
      }
      bool all_finished = true;
      for (Hosted& h : hosted_) {
        h.component->Poll();
        if (h.state == ComponentState::kRunning &&
            (h.stats->failed.load(std::memory_order_acquire) ||
             h.tick_stats->failed.load(std::memory_order_acquire) || h.component->Failed())) {
          h.state = ComponentState::kFailed;
          log_->error("{} failed: {}; stopping the process", h.name,
                      h.component->last_error().empty() ? std::string("its step returned a failure")
                                                        : h.component->last_error());
          exit_code = 1;
        }
        if (h.state == ComponentState::kRunning && h.component->Finished())
          h.state = ComponentState::kFinished;
        all_finished = all_finished && h.state == ComponentState::kFinished;
      }
      PublishStatus(false);
      if (exit_code != 0) break;
      if (all_finished && o_.exit_when_finished) break;
      std::this_thread::sleep_for(10ms);
    }
    return exit_code;
  }

  // "" while the other hosts run their part, else why this host's running components must fail:
  // a component there failed (in its words: stopped before its end counts, see Stop) or a host is
  // lost (LostHost). Only while a component here still runs: what a peer does after our own end
  // is its own stop. (This host's failures are its launcher's to handle.)
  std::string PeerFailure() const {
    const bool running = std::any_of(hosted_.begin(), hosted_.end(), [](const Hosted& h) {
      return h.state == ComponentState::kRunning;
    });
    if (!running) return "";
    for (const auto& [name, state] : seen_) {
      const HostSpec* there = nullptr;
      if (deploy_.ProcessOf(name, &there) == nullptr || there == host_) continue;
      if (state == ComponentState::kFailed) {
        const std::string& why = peer_errors_.at(name);
        return Placement(deploy_, name) + " failed" + (why.empty() ? "" : ": " + why);
      }
      // A component's states only go forward within its process: back is a new process.
      if (state < ComponentState::kRunning && peer_ran_.count(name))
        return Placement(deploy_, name) + " restarted during the run (it reports " +
               messages::ToString(state) +
               " again): a process that left a run does not rejoin it (its new process refuses "
               "to start)";
    }
    return LostHost();
  }

  // "" while every process heard runs this deployment (the same digest), else which does not and
  // what differs (deployment_digest.hpp). Not at once (at_once false): until what differs is known
  // or kDigestWait has passed since the first different digest, "" (the start waits meanwhile).
  std::string AnotherDeployment(bool at_once) const {
    for (const auto& [process, peer] : peer_digests_) {
      if (peer.whole == digest_.whole) continue;
      const std::string host_name = HostOfProcess(process);
      const std::vector<std::string> differs = Differences(digest_, peer, host_name);
      if (!at_once && differs.empty() && !peer.Complete() &&
          Clock::now() - first_other_digest_ < kDigestWait)
        continue;
      return "process " + process + " on host " + host_name + " runs another deployment (digest " +
             ShortHex(peer.whole) + ", here " + ShortHex(digest_.whole) + "): " +
             (differs.empty() ? std::string("which of its ") + std::to_string(peer.count) +
                                    " entries differ did not arrive in time"
                              : Joined(differs, "; ")) +
             "; every host must run the same crest, deploy file, parameters, QoS and security "
             "files";
    }
    return "";
  }

  // Every entry of this process's digest, three times over, before it goes: the peer it refused
  // may not have heard which of them differ yet, and names them from these.
  void SayEveryEntry() {
    for (size_t i = 0; i < 3 * digest_.entries.size(); i += hosted_.size()) {
      PublishStatus(true);
      std::this_thread::sleep_for(10ms);
    }
  }

  // "" unless another process of the run is past its start while this one has not said ready:
  // nobody runs before every component said ready, so this one was restarted (or started late)
  // into a run under way. It is refused: the run's loop and records began without it (issue 37,
  // item 4: a far host restarted never got its controller ready; the actuator dropped 228 commands,
  // no cause named). The others fail on its restart (PeerFailure).
  std::string UnderWay() const {
    // Once this process said ready, a peer may start running before this one has heard everyone
    // else say so: only a process that has not said ready yet can come late.
    if (std::any_of(hosted_.begin(), hosted_.end(),
                    [](const Hosted& h) { return h.state != ComponentState::kConfigured; }))
      return "";
    for (const auto& [name, state] : seen_) {
      if (state < ComponentState::kRunning || name.rfind("launcher@", 0) == 0) continue;
      if (std::any_of(hosted_.begin(), hosted_.end(),
                      [&](const Hosted& h) { return h.name == name; }))
        continue;
      return "the run is already under way (" + Placement(deploy_, name) + " reports " +
             messages::ToString(state) +
             "): a process that left a run, or comes after its start, cannot join it; start "
             "every host anew, with a new " +
             kRunIdVariable;
    }
    return "";
  }

  // The QoS incompatibilities the middleware reported on this process's DDS bus, "" when none.
  std::string QosConflicts() const {
    if (!external_) return "";
    std::vector<std::string> out;
    for (const transport::QosConflict& c : external_->QosConflicts()) out.push_back(c.Describe());
    return Joined(out, "; ");
  }

  // The host of a process of the deployment ("?" for a name it does not have).
  std::string HostOfProcess(const std::string& process) const {
    for (const HostSpec& h : deploy_.hosts)
      for (const ProcessSpec& p : h.processes)
        if (p.name == process) return h.name;
    return "?";
  }

  // "" while every process of the other hosts is heard (or done), else which host is lost and
  // what it runs.
  std::string LostHost() const {
    const Clock::time_point now = Clock::now();
    for (const HostSpec& h : deploy_.hosts) {
      if (&h == host_) continue;
      std::vector<std::string> silent;
      double silent_s = 0.0;
      for (const ProcessSpec& p : h.processes) {
        const bool done = std::all_of(p.components.begin(), p.components.end(), [&](auto& c) {
          const auto it = seen_.find(c);
          return it != seen_.end() && it->second >= ComponentState::kFinished;
        });
        const auto heard = heard_from_.find(p.name);
        if (done || heard == heard_from_.end() || now - heard->second <= kPeerLease) continue;
        silent.push_back("process " + p.name + " (" + Joined(p.components) + ")");
        silent_s = std::max(silent_s, std::chrono::duration<double>(now - heard->second).count());
      }
      if (!silent.empty())
        return "host " + h.name + " lost: no status from " + Joined(silent) + " for " +
               FormatFixed(silent_s, 1) + " s (the lease is " +
               FormatNumber(std::chrono::duration<double>(kPeerLease).count()) +
               " s): the link or the host is down";
    }
    return "";
  }

  // The components, each with where it runs when that is another process (Placement).
  std::string Where(const std::vector<std::string>& components) const {
    std::vector<std::string> out;
    for (const std::string& c : components)
      out.push_back(deploy_.ProcessOf(c) && deploy_.ProcessOf(c) != process_ ? Placement(deploy_, c)
                                                                             : c);
    return Joined(out);
  }

  // Rate loop and triggers off, every component to its safe stop, the last status, the summary.
  void Stop() {
    if (rate_loop_) {
      rate_loop_->Stop();
      log_->info(
          "rate loop at {} Hz: {} periods late by more than a period; lateness of the wake-ups {}",
          rate_loop_->rate_hz(), rate_loop_->missed(), rate_loop_->lateness().Summary());
    }
    for (Hosted& h : hosted_) {
      const bool finished = h.component->Finished();  // its safe stop may finish its work
      h.component->BindTrigger({});
      h.component->SafeStop();
      h.component->Poll();
      // What stopping found (a record that could not be written whole) fails it still.
      if (h.state != ComponentState::kFailed && h.component->Failed()) {
        h.state = ComponentState::kFailed;
        log_->error("{} failed as it stopped: {}", h.name, h.component->last_error());
        failed_at_stop_ = true;
      }
      // Stopped before its end (a launcher interrupted, stopping a failed run, or killed): it
      // did not do its part, and the other hosts of the run must learn so from its last status
      // (before, an identifier interrupted at sample 4799 of 600000 said "finished" and the stage
      // ran on to "ok true"). A requested stop is still a clean one (exit 0); a hang-up is not.
      if (h.state == ComponentState::kRunning && !finished) {
        const std::string at = std::to_string(h.component->counters().samples);
        h.state = ComponentState::kFailed;
        if (g_signal == SIGHUP) {
          h.failed_because = "hung up at sample " + at +
                             ", before the run's end (SIGHUP: its launcher, pid " +
                             std::to_string(parent_) + ", died, or its terminal closed)";
          log_->error("{} failed: {}", h.name, h.failed_because);
          failed_at_stop_ = true;
        } else {
          const char* by = g_signal != 0 ? sigabbrev_np(g_signal) : nullptr;
          h.failed_because = (by ? std::string("stopped by SIG") + by : std::string("stopped")) +
                             " at sample " + at + ", before the run's end";
          log_->info("{}: {}", h.name, h.failed_because);
        }
      }
      if (h.state != ComponentState::kFailed) h.state = ComponentState::kFinished;
    }
    PublishStatus(true);
    for (const Hosted& h : hosted_) {
      const Counters c = h.component->counters();
      log_->info(
          "{}: {} samples, {} sequence gaps, {} invalid dropped, {} failed writes, {} missed "
          "deadlines, step time max {:.1f} us",
          h.name, c.samples, c.sequence_gaps, c.invalid_dropped, c.failed_writes,
          c.missed_deadlines, static_cast<double>(h.reported().max_ns.load()) / 1e3);
      if (h.stats->histogram.count() > 0)
        log_->info("{}: step time {}", h.name, h.stats->histogram.Summary());
      if (h.tick_stats->histogram.count() > 0)
        log_->info("{}: tick time {}", h.name, h.tick_stats->histogram.Summary());
    }
    log_->info("stopped");
  }

  // Every endpoint before the buses that own them (a DDS writer deleted after its participant
  // is a use after free).
  void Release() {
    rate_loop_.reset();
    for (Hosted& h : hosted_) h.component->BindTrigger({});
    hosted_.clear();
    status_out_ = {};
    status_in_ = {};
    local_.reset();
    external_.reset();
  }

  const ProcessOptions& o_;
  const Catalog& catalog_;
  const ComponentFactory& factory_;
  std::shared_ptr<spdlog::logger> log_;
  DeploySpec deploy_;
  const ProcessSpec* process_ = nullptr;
  const HostSpec* host_ = nullptr;
  RunSettings run_;
  std::unique_ptr<transport::Bus> external_, local_;
  std::vector<Hosted> hosted_;
  transport::Publisher<messages::ComponentStatus> status_out_;
  transport::Subscriber<messages::ComponentStatus> status_in_;
  std::map<std::string, ComponentState> seen_;      // from sealed statuses only
  DeploymentDigest digest_;                         // what this process runs
  std::map<std::string, PeerDigest> peer_digests_;  // what the others said they run
  Clock::time_point first_other_digest_{};          // the first that differed
  Clock::time_point first_conflict_{};              // the first QoS conflict reported
  std::set<std::string> peer_ran_;                  // the components seen running (or past it)
  std::set<std::string> launched_;  // the components whose process a launcher started
  std::map<std::string, std::string> peer_errors_;       // component -> its last error, as seen_
  std::map<std::string, Clock::time_point> heard_from_;  // process -> its last sealed status
  const pid_t parent_ = getppid();  // its launcher, when one started it: named when it hangs up
  Clock::time_point next_wait_note_ = Clock::now() + 5s;
  StatusSeal seal_;
  Clock::time_point refusal_noted_{};
  Clock::time_point last_status_ = Clock::now();
  Clock::time_point ready_deadline_;
  uint64_t status_k_ = StatusIndexBase();
  std::unique_ptr<RateLoop> rate_loop_;
  bool failed_at_stop_ = false;  // a component failed as it stopped (Stop): the process exits 1
};

}  // namespace

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
}

bool StopRequested() { return g_stop.load(); }

int RunProcess(const ProcessOptions& o, const Catalog& catalog, const ComponentFactory& factory) {
  return ProcessHost(o, catalog, factory).Run();
}

}  // namespace crest::runtime
