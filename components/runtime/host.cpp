#include "runtime/host.hpp"

#include <signal.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>
#include <set>
#include <thread>

#include "common/errors.hpp"
#include "runtime/component.hpp"

namespace crest::runtime {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::atomic<bool> g_stop{false};
void OnStop(int) { g_stop = true; }

// Step time and sample counts of one component, written on the stepping thread.
struct StepStats {
  std::atomic<int64_t> last_ns{0}, max_ns{0};
  std::atomic<uint64_t> steps{0};
};

struct Hosted {
  std::string name;
  std::unique_ptr<Component> component;
  std::unique_ptr<StepStats> stats = std::make_unique<StepStats>();
  ComponentState state = ComponentState::kConfigured;
  uint64_t last_steps = 0;
  std::vector<std::function<bool()>> link_checks;  // run until true, before the component is ready
  bool LinksProven() {
    std::erase_if(link_checks, [](std::function<bool()>& check) { return check(); });
    return link_checks.empty();
  }
};

messages::ComponentStatus Status(const Hosted& h, double period_s, uint64_t k) {
  messages::ComponentStatus s{};
  s.k = k;
  s.stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
  messages::SetText(s.name, h.name);
  s.state = static_cast<uint8_t>(h.state);
  const Counters c = h.component->counters();
  s.samples = c.samples;
  s.late = c.late;
  s.missed_deadlines = c.missed_deadlines;
  s.sequence_gaps = c.sequence_gaps;
  s.invalid_dropped = c.invalid_dropped;
  s.failed_writes = c.failed_writes;
  const uint64_t steps = h.stats->steps.load();
  s.rate_hz = period_s > 0.0 ? static_cast<double>(steps - h.last_steps) / period_s : 0.0;
  s.step_time_last_us = static_cast<double>(h.stats->last_ns.load()) / 1e3;
  s.step_time_max_us = static_cast<double>(h.stats->max_ns.load()) / 1e3;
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

int RunProcess(const ProcessOptions& o, const ComponentFactory& factory) {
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
    deploy = LoadDeploy(o.deploy);
    OverrideBuses(deploy, o.bus);
    OverrideParams(deploy, o.params);
    if (o.domain >= 0) deploy.domain_id = o.domain;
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
      ComponentContext ctx(kind, deploy.params.at(kind), run, deploy, *process, local.get(), external.get());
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
  log->info("configured {} ({}), {} bus, domain {}, {} samples at {} Hz, {}", process->name,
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
  std::map<std::string, uint8_t> seen;
  auto last_status = Clock::now();
  uint64_t status_k = 0;
  auto publish_status = [&](bool force) {
    const auto now = Clock::now();
    const double period = std::chrono::duration<double>(now - last_status).count();
    if (!force && period < 0.1) return;
    for (Hosted& h : hosted) {
      status_out.Write(Status(h, period, ++status_k));
      h.last_steps = h.stats->steps.load();
    }
    last_status = now;
  };
  auto collect_status = [&] {
    messages::ComponentStatus s;
    while (status_in.Take(s) == transport::ReadStatus::kNew) seen[messages::Text(s.name)] = s.state;
    for (const Hosted& h : hosted) seen[h.name] = static_cast<uint8_t>(h.state);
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
        if (h.state != ComponentState::kReady) log->error("{} never became ready (its peers did not connect): {}", h.name, h.component->last_error());
      return 1;
    }
    std::this_thread::sleep_for(10ms);
  }
  log->info("ready");

  for (Hosted& h : hosted) {
    Component* c = h.component.get();
    StepStats* stats = h.stats.get();
    h.component->BindTrigger([c, stats] {
      const auto t0 = Clock::now();
      c->Step();
      const int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
      stats->last_ns.store(ns, std::memory_order_relaxed);
      if (ns > stats->max_ns.load(std::memory_order_relaxed)) stats->max_ns.store(ns, std::memory_order_relaxed);
      stats->steps.fetch_add(1, std::memory_order_relaxed);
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
        if (!seen.count(e) || seen[e] < static_cast<uint8_t>(ComponentState::kReady)) missing += (missing.empty() ? "" : ", ") + e;
      if (missing.empty()) break;
      if (Clock::now() > next_note) {
        log->info("waiting for {} to report ready", missing);
        next_note += 1s;
      }
      if (g_stop) break;
      if (Clock::now() > ready_deadline) {
        for (const std::string& e : expected)
          if (!seen.count(e) || seen[e] < static_cast<uint8_t>(ComponentState::kReady)) log->error("{} never reported ready", e);
        return 1;
      }
      std::this_thread::sleep_for(10ms);
    }
    if (!g_stop) {
      log->info("all components ready: starting the clock");
      h.component->Start();
    }
  }

  int exit_code = 0;
  while (!g_stop) {
    bool all_finished = true;
    for (Hosted& h : hosted) {
      h.component->Poll();
      if (h.state == ComponentState::kRunning && h.component->Finished()) h.state = ComponentState::kFinished;
      all_finished = all_finished && h.state == ComponentState::kFinished;
    }
    publish_status(false);
    if (all_finished && o.exit_when_finished) break;
    std::this_thread::sleep_for(10ms);
  }
  for (Hosted& h : hosted) {
    h.component->BindTrigger({});
    h.component->SafeStop();
    h.component->Poll();
    if (h.state != ComponentState::kFinished) h.state = ComponentState::kFinished;
  }
  publish_status(true);
  for (const Hosted& h : hosted) {
    const Counters c = h.component->counters();
    log->info("{}: {} samples, {} sequence gaps, {} invalid dropped, {} failed writes, {} missed deadlines, step time max {:.1f} us",
              h.name, c.samples, c.sequence_gaps, c.invalid_dropped, c.failed_writes, c.missed_deadlines,
              static_cast<double>(h.stats->max_ns.load()) / 1e3);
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
