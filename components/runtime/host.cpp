#include "runtime/host.hpp"

#include <pthread.h>
#include <signal.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>
#include <sys/prctl.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <map>
#include <set>
#include <thread>

#include "common/errors.hpp"
#include "runtime/component.hpp"
#include "runtime/latency_histogram.hpp"

namespace crest::runtime {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::atomic<bool> g_stop{false};
void OnStop(int) { g_stop = true; }

// Step time and sample counts of one component, written on the stepping thread.
struct StepStats {
  std::atomic<int64_t> last_ns{0}, max_ns{0};
  std::atomic<uint64_t> missed_periods{
      0};                           // ticks served more than one period late (tick stats only)
  std::atomic<bool> failed{false};  // a Step returned StepStatus::kFailed
  LatencyHistogram histogram;       // one writer: the thread that steps (or ticks) the component
  void Record(int64_t ns) noexcept {
    histogram.Add(ns);
    last_ns.store(ns, std::memory_order_relaxed);
    if (ns > max_ns.load(std::memory_order_relaxed)) max_ns.store(ns, std::memory_order_relaxed);
  }
};

int64_t MonotonicNs() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

// The rate loop of a realtime process: one thread that sleeps to absolute deadlines start + k T
// (clock_nanosleep on CLOCK_MONOTONIC, so lateness never accumulates) and ticks the components that
// act on the wall clock. A period served more than one period late is a missed deadline; periods
// are never skipped (a late wake-up ticks every period due, oldest first).
class RateLoop {
 public:
  struct Ticked {
    Component* component;
    StepStats* stats;
    uint64_t every = 1;  // ticked every this many periods of the loop
  };
  RateLoop(std::vector<Ticked> ticked, double rate_hz, int priority, double spin_us,
           spdlog::logger& log)
      : ticked_(std::move(ticked)),
        rate_hz_(rate_hz),
        priority_(priority),
        spin_ns_(std::llround(spin_us * 1e3)),
        log_(log) {
    thread_ = std::thread([this] { Run(); });
  }
  ~RateLoop() { Stop(); }
  void Stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  // After Stop.
  const LatencyHistogram& lateness() const { return lateness_; }
  uint64_t missed() const { return missed_; }
  double rate_hz() const { return rate_hz_; }

 private:
  void Run() {
    // Linux lets a normal thread's timers fire up to 50 us late (timer slack) to batch wake-ups:
    // a whole period at 20 kHz. 1 ns asks for none (SCHED_FIFO threads have none anyway).
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    if (priority_ > 0) {
      sched_param sp{};
      sp.sched_priority = priority_;
      // Raised here, after every DDS entity of the process exists (their threads keep theirs).
      if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); rc != 0) {
        log_.warn(
            "rate loop: SCHED_FIFO priority {} not permitted ({}): running at normal priority",
            priority_, std::strerror(rc));
      } else {
        log_.info("rate loop: SCHED_FIFO priority {}", priority_);
      }
    }
    const int64_t start = MonotonicNs();
    const double period_ns = 1e9 / rate_hz_;
    const int64_t one_period = std::llround(period_ns);
    uint64_t period = 1;
    auto deadline_of = [&](uint64_t k) {
      return start + std::llround(static_cast<double>(k) * period_ns);
    };
    while (!stop_.load(std::memory_order_relaxed)) {
      const int64_t deadline = deadline_of(period);
      const int64_t wake = deadline - spin_ns_;
      timespec ts{static_cast<time_t>(wake / 1000000000), static_cast<long>(wake % 1000000000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
      while (spin_ns_ > 0 && MonotonicNs() < deadline) {
      }
      const int64_t now = MonotonicNs();
      for (; deadline_of(period) <= now && !stop_.load(std::memory_order_relaxed); ++period) {
        const int64_t late = now - deadline_of(period);
        lateness_.Add(late);
        const bool missed = late > one_period;
        missed_ += missed ? 1 : 0;
        for (const Ticked& t : ticked_) {
          if (period % t.every != 0) continue;
          const int64_t t0 = MonotonicNs();
          t.component->Tick(period, late);
          t.stats->Record(MonotonicNs() - t0);
          if (missed) t.stats->missed_periods.fetch_add(1, std::memory_order_relaxed);
        }
      }
    }
  }

  std::vector<Ticked> ticked_;
  double rate_hz_;
  int priority_;
  int64_t spin_ns_;
  spdlog::logger& log_;
  std::atomic<bool> stop_{false};
  LatencyHistogram lateness_;
  uint64_t missed_ = 0;
  std::thread thread_;
};

struct Hosted {
  std::string name;
  std::unique_ptr<Component> component;
  std::unique_ptr<StepStats> stats =
      std::make_unique<StepStats>();  // Step, on its trigger's thread
  std::unique_ptr<StepStats> tick_stats =
      std::make_unique<StepStats>();  // Tick, on the rate loop's
  // What status reports as the step: the rate loop's ticks for a component that is only ticked
  // (the realtime emulator), else its triggered steps.
  // (The atomics only: the histograms belong to their writers until the run has stopped.)
  const StepStats& reported() const {
    return stats->max_ns.load() == 0 && tick_stats->max_ns.load() > 0 ? *tick_stats : *stats;
  }
  ComponentState state = ComponentState::kConfigured;
  uint64_t last_samples = 0;  // at the previous status: the rate is samples per second
  std::vector<std::function<bool()>> link_checks;  // run until true, before the component is ready
  bool LinksProven() {
    std::erase_if(link_checks, [](std::function<bool()>& check) { return check(); });
    return link_checks.empty();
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
  s.rate_hz = period_s > 0.0 && c.samples >= h.last_samples
                  ? static_cast<double>(c.samples - h.last_samples) / period_s
                  : 0.0;
  s.step_time_last_us = static_cast<double>(h.reported().last_ns.load()) / 1e3;
  s.step_time_max_us = static_cast<double>(h.reported().max_ns.load()) / 1e3;
  messages::SetText(s.last_error, h.component->last_error());
  return s;
}

}  // namespace

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool StopRequested() { return g_stop.load(); }

int RunProcess(const ProcessOptions& o, const Catalog& catalog, const ComponentFactory& factory) {
  spdlog::drop("crest:" + o.process);  // a process hosted twice (tests) gets a fresh logger
  auto log = spdlog::stderr_logger_mt("crest:" + o.process);
  log->set_pattern("[%H:%M:%S.%e] [%n] %l: %v");
  // Components log through the default logger: to stderr as well, never into the stdout of a
  // launcher printing JSON.
  spdlog::set_default_logger(log);
  InstallStopHandlers();

  DeploySpec deploy;
  const ProcessSpec* process = nullptr;
  const HostSpec* host = nullptr;
  RunSettings run;
  std::unique_ptr<transport::Bus> external, local;
  std::vector<Hosted> hosted;
  try {
    deploy = LoadDeploy(o.deploy, catalog);
    OverrideBuses(deploy, o.bus);
    OverrideParams(deploy, o.params);
    if (o.domain >= 0) deploy.domain_id = o.domain;
    CheckRunnable(deploy);
    for (const HostSpec& h : deploy.hosts)
      for (const ProcessSpec& p : h.processes)
        if (p.name == o.process) process = &p, host = &h;
    if (!process) throw InvalidSpec(o.deploy.string() + ": no process named '" + o.process + "'");
    run.mode = deploy.mode;
    run.sample_rate_hz = deploy.sample_rate_hz;
    run.samples = deploy.Samples(o.duration_s > 0.0 ? o.duration_s : deploy.duration_s);
    run.allow_uncertified = o.allow_uncertified;
    run.expect_config = o.expect_config;
    run.with_launcher = o.with_launcher;
    run.run_dir = o.run_dir;

    transport::BusOptions bus = BusOptionsFor(deploy, *host, "crest:" + process->name);
    if (process->bus != "memory") {
      bus.backend = process->bus;
      external = transport::Bus::Create(bus);
    }
    if (process->components.size() > 1 || process->bus == "memory") {
      transport::BusOptions m = bus;
      m.backend = "memory";
      m.partition = "process:" + process->name;
      local = transport::Bus::Create(m);
    }
    for (const std::string& kind : process->components) {
      Hosted h;
      h.name = kind;
      h.component = factory(kind);
      ComponentContext ctx(kind, deploy.params.at(kind), run, deploy, *process, local.get(),
                           external.get());
      h.component->Configure(ctx);
      h.link_checks = ctx.TakeLinkChecks();
      hosted.push_back(std::move(h));
    }
  } catch (const InvalidSpec& e) {
    log->error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
  log->info(
      "configured {} ({}), {} bus, domain {}, {} samples at {} Hz, {}", process->name,
      [&] {
        std::string s;
        for (const auto& h : hosted) s += (s.empty() ? "" : ", ") + h.name;
        return s;
      }(),
      process->bus, deploy.domain_id, run.samples, run.sample_rate_hz,
      std::string(transport::ToString(deploy.mode)));

  // Health of every component of this process, and of everyone else (for the start barrier).
  // A memory-bus process has no DDS bus: its components only see each other (and its status
  // stays inside, where no launcher can read it).
  transport::Bus& status_bus = external ? *external : *local;
  auto status_out = status_bus.CreatePublisher<messages::ComponentStatus>();
  auto status_in = status_bus.CreateSubscriber<messages::ComponentStatus>();
  std::map<std::string, ComponentState> seen;
  auto last_status = Clock::now();
  uint64_t status_k = 0;
  auto publish_status = [&](bool force) {
    const auto now = Clock::now();
    const double period = std::chrono::duration<double>(now - last_status).count();
    if (!force && period < 0.1) return;
    for (Hosted& h : hosted) {
      status_out.Write(Status(h, period, ++status_k));
      h.last_samples = h.component->counters().samples;
    }
    last_status = now;
  };
  auto collect_status = [&] {
    messages::ComponentStatus s;
    while (status_in.Take(s) == transport::ReadStatus::kNew) seen[messages::Text(s.name)] = s.state;
    for (const Hosted& h : hosted) seen[h.name] = h.state;
  };

  // Wait until every component here has its peers.
  const auto ready_deadline = Clock::now() + std::chrono::duration<double>(o.ready_timeout_s);
  for (;;) {
    bool all = true;
    for (Hosted& h : hosted) {
      h.component->Poll();
      if (h.state == ComponentState::kConfigured && h.component->Ready() && h.LinksProven())
        h.state = ComponentState::kReady;
      all = all && h.state == ComponentState::kReady;
    }
    publish_status(false);
    if (all) break;
    if (g_stop) return 0;
    if (Clock::now() > ready_deadline) {
      for (const Hosted& h : hosted)
        if (h.state != ComponentState::kReady)
          log->error("{} never became ready (its peers did not connect): {}", h.name,
                     h.component->last_error());
      return 1;
    }
    std::this_thread::sleep_for(10ms);
  }
  log->info("ready");
  // Realtime: memory locked now that every DDS entity exists (it takes tens of ms: before the
  // clock).
  if (deploy.mode == transport::Mode::kRealtime && deploy.realtime.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      log->warn("mlockall not permitted ({}): memory is not locked, page faults may delay the loop",
                std::strerror(errno));
    } else {
      log->info("memory locked (mlockall)");
    }
  }

  for (Hosted& h : hosted) {
    Component* c = h.component.get();
    StepStats* stats = h.stats.get();
    h.component->BindTrigger([c, stats] {
      const int64_t t0 = MonotonicNs();
      const StepStatus status = c->Step();
      stats->Record(MonotonicNs() - t0);
      // Acted on by the host thread (below): the component is failed and the process exits 1.
      if (status == StepStatus::kFailed) stats->failed.store(true, std::memory_order_release);
    });
    h.state = ComponentState::kRunning;
  }

  // The clock owner starts the run once every component of the deployment (and the launcher) is
  // ready: no sample is written before every reader exists.
  for (Hosted& h : hosted) {
    if (!h.component->IsClockOwner()) continue;
    std::set<std::string> expected;
    for (const std::string& c : deploy.Components()) expected.insert(c);
    if (o.with_launcher) expected.insert("launcher");
    auto next_note = Clock::now() + 1s;
    for (;;) {
      collect_status();
      publish_status(false);
      std::string missing;
      for (const std::string& e : expected)
        if (!seen.count(e) || seen[e] < ComponentState::kReady)
          missing += (missing.empty() ? "" : ", ") + e;
      if (missing.empty()) break;
      if (Clock::now() > next_note) {
        log->info("waiting for {} to report ready", missing);
        next_note += 1s;
      }
      if (g_stop) break;
      if (Clock::now() > ready_deadline) {
        for (const std::string& e : expected)
          if (!seen.count(e) || seen[e] < ComponentState::kReady)
            log->error("{} never reported ready", e);
        return 1;
      }
      std::this_thread::sleep_for(10ms);
    }
    if (!g_stop) {
      log->info("all components ready: starting the clock");
      h.component->Start();
    }
  }

  // Realtime: the rate loop starts right after the clock (a gap here is a gap in the stage's time).
  std::unique_ptr<RateLoop> rate_loop;
  if (deploy.mode == transport::Mode::kRealtime) {
    // The loop runs at the fastest rate any of them needs, each ticked at its own (a watchdog
    // needs no 20 kHz wake-ups: each one is a context switch on the cores the loop needs).
    std::vector<RateLoop::Ticked> ticked;
    double loop_rate = 0.0;
    for (Hosted& h : hosted)
      if (h.component->WantsTicks())
        loop_rate = std::max(
            loop_rate, std::min(run.sample_rate_hz, h.component->TickRateHz(run.sample_rate_hz)));
    for (Hosted& h : hosted) {
      if (!h.component->WantsTicks()) continue;
      const double rate = std::min(loop_rate, h.component->TickRateHz(run.sample_rate_hz));
      ticked.push_back({h.component.get(), h.tick_stats.get(),
                        static_cast<uint64_t>(std::max(1.0, std::round(loop_rate / rate)))});
    }
    if (!ticked.empty() && !g_stop)
      rate_loop = std::make_unique<RateLoop>(std::move(ticked), loop_rate, deploy.realtime.priority,
                                             deploy.realtime.spin_us, *log);
  }

  int exit_code = 0;
  while (!g_stop) {
    bool all_finished = true;
    for (Hosted& h : hosted) {
      h.component->Poll();
      if (h.state == ComponentState::kRunning && h.stats->failed.load(std::memory_order_acquire)) {
        h.state = ComponentState::kFailed;
        log->error("{} failed: {}; stopping the process", h.name,
                   h.component->last_error().empty() ? std::string("its step returned a failure")
                                                     : h.component->last_error());
        exit_code = 1;
      }
      if (h.state == ComponentState::kRunning && h.component->Finished())
        h.state = ComponentState::kFinished;
      all_finished = all_finished && h.state == ComponentState::kFinished;
    }
    publish_status(false);
    if (exit_code != 0) break;
    if (all_finished && o.exit_when_finished) break;
    std::this_thread::sleep_for(10ms);
  }
  if (rate_loop) {
    rate_loop->Stop();
    log->info(
        "rate loop at {} Hz: {} periods late by more than a period; lateness of the wake-ups {}",
        rate_loop->rate_hz(), rate_loop->missed(), rate_loop->lateness().Summary());
  }
  for (Hosted& h : hosted) {
    h.component->BindTrigger({});
    h.component->SafeStop();
    h.component->Poll();
    if (h.state != ComponentState::kFailed) h.state = ComponentState::kFinished;
  }
  publish_status(true);
  for (const Hosted& h : hosted) {
    const Counters c = h.component->counters();
    log->info(
        "{}: {} samples, {} sequence gaps, {} invalid dropped, {} failed writes, {} missed "
        "deadlines, step time max {:.1f} us",
        h.name, c.samples, c.sequence_gaps, c.invalid_dropped, c.failed_writes, c.missed_deadlines,
        static_cast<double>(h.reported().max_ns.load()) / 1e3);
    if (h.stats->histogram.count() > 0)
      log->info("{}: step time {}", h.name, h.stats->histogram.Summary());
    if (h.tick_stats->histogram.count() > 0)
      log->info("{}: tick time {}", h.name, h.tick_stats->histogram.Summary());
  }
  log->info("stopped");
  // Every endpoint before the buses that own them (a DDS writer deleted after its participant
  // is a use after free).
  hosted.clear();
  status_out = {};
  status_in = {};
  local.reset();
  external.reset();
  return exit_code;
}

}  // namespace crest::runtime
