// crest launch DEPLOY.yaml [--host NAME] [--bus B] [--duration-s T] [--record FILE.csv] ...
//
// Checks the whole deployment (every parameter file, the controller's certificate) before starting
// anything, starts this host's processes, waits for every component (the clock owner starts the
// run once all are ready), records the loop signals as they arrive, and stops everything cleanly.
// A process that dies is named with its exit status; the others are stopped (the actuator goes to
// its safe value) and crest launch exits non-zero, keeping everything recorded up to then.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "crest/cli.hpp"
#include "io/record.hpp"
#include "registry/registry.hpp"
#include "studies/in_process_loop.hpp"
#include "runtime/component.hpp"

namespace crest::cli {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

struct LaunchOptions {
  std::string deploy;
  std::string host;
  std::string bus;
  std::string params;
  bool progress = false;
  double duration_s = 0.0;
  std::string record;
  int domain = -1;
  std::string update;
  bool allow_uncertified = false;
  std::string run_dir = ".";
  bool json = false;
  double timeout_s = 60.0;
};

volatile sig_atomic_t g_interrupted = 0;
void OnInterrupt(int) { g_interrupted = 1; }

struct Child {
  std::string name;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
};

std::string Describe(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  return "status " + std::to_string(status);
}


int RunLaunch(const LaunchOptions& o) {
  runtime::DeploySpec spec = runtime::LoadDeploy(o.deploy, components::CrestCatalog());
  runtime::OverrideBuses(spec, o.bus);
  runtime::OverrideParams(spec, o.params);
  if (o.domain >= 0) spec.domain_id = o.domain;
  components::CheckDeployment(spec, o.allow_uncertified);
  const runtime::HostSpec* host = nullptr;
  if (!o.host.empty()) {
    host = spec.FindHost(o.host);
    if (!host) throw InvalidSpec("--host " + o.host + ": no such host in " + o.deploy);
  } else if (spec.hosts.size() == 1) {
    host = &spec.hosts.front();
  } else {
    std::string names;
    for (const auto& h : spec.hosts) names += (names.empty() ? "" : ", ") + h.name;
    throw InvalidSpec(o.deploy + " has several hosts (" + names + "): say which with --host");
  }
  const double duration = o.duration_s > 0.0 ? o.duration_s : spec.duration_s;
  const uint64_t samples = spec.Samples(duration);
  std::optional<studies::FractionsUpdate> update;
  if (!o.update.empty()) {
    if (!spec.params.count("reset_controller")) throw InvalidSpec("--update: the deployment has no reset_controller");
    const components::ControllerParams cp = components::LoadControllerParams(spec.params.at("reset_controller"), spec.sample_rate_hz);
    update = studies::ParseFractionsUpdate(o.update, cp.controller.controller);
    if (update->apply_k >= samples) throw InvalidSpec("--update: sample " + std::to_string(update->apply_k) + " is past the run's " + std::to_string(samples));
  }

  // The launcher's own endpoints: it records, answers for itself in the start barrier, and sends
  // configuration. It joins the controller's DDS bus (any DDS bus when the controller's is memory).
  std::string launcher_bus;
  if (const runtime::ProcessSpec* p = spec.ProcessOf("reset_controller"); p && p->bus != "memory") launcher_bus = p->bus;
  for (const auto& h : spec.hosts)
    for (const auto& p : h.processes)
      if (launcher_bus.empty() && p.bus != "memory") launcher_bus = p.bus;
  if (launcher_bus.empty()) throw InvalidSpec(o.deploy + ": crest launch needs a DDS bus to observe the run (every process uses memory)");
  transport::BusOptions bus = runtime::BusOptionsFor(spec, *host, "crest:launcher");
  bus.backend = launcher_bus;
  auto b = transport::Bus::Create(bus);
  auto signals = b->CreateSubscriber<messages::LoopSignals>();
  auto statuses = b->CreateSubscriber<messages::ComponentStatus>();
  auto answers = b->CreateSubscriber<messages::ConfigStatus>();
  auto responses = b->CreateSubscriber<messages::FrequencyResponse>();
  auto status_out = b->CreatePublisher<messages::ComponentStatus>();
  auto config_out = b->CreatePublisher<messages::ControllerConfig>();
  if (update) {
    // Transient local: the controller gets it when it joins, before the clock starts, and applies
    // it at the sample it names.
    messages::ControllerConfig c;
    c.k = update->apply_k;
    c.config_id = 1;
    c.kind = messages::ConfigKind::kFractions;
    c.gamma = update->gamma;
    c.p = update->p;
    config_out.Write(c);
  }
  std::unique_ptr<io::RecordWriter> record;
  if (!o.record.empty()) record = std::make_unique<io::RecordWriter>(o.record, spec.sample_rate_hz);

  struct sigaction sa {};
  sa.sa_handler = OnInterrupt;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::vector<Child> children;
  const auto start = Clock::now();
  for (const runtime::ProcessSpec& p : host->processes) {
    std::vector<std::string> args{"process", o.deploy, "--process", p.name, "--domain", std::to_string(spec.domain_id),
                                  "--duration-s", std::to_string(duration), "--with-launcher", "--run-dir", o.run_dir};
    if (!o.bus.empty()) args.insert(args.end(), {"--bus", o.bus});
    if (!o.params.empty()) args.insert(args.end(), {"--params", o.params});
    if (o.allow_uncertified) args.push_back("--allow-uncertified");
    if (update && std::find(p.components.begin(), p.components.end(), "reset_controller") != p.components.end())
      args.push_back("--expect-config");
    children.push_back({p.name, SpawnSelf(args)});
  }

  // Realtime: how long the watchdogs get after a process dies before the launcher stops the rest.
  std::chrono::duration<double> grace{0.0};
  if (spec.mode == transport::Mode::kRealtime && spec.params.count("actuator_output")) {
    const components::ActuatorParams actuator = components::LoadActuatorParams(spec.params.at("actuator_output"));
    grace = std::chrono::duration<double>(2.0 * actuator.watchdog_periods / spec.sample_rate_hz + 0.1);
  }
  Clock::time_point failed_at{};
  std::map<std::string, messages::ComponentState> states;
  std::map<std::string, messages::ComponentStatus> last_status_of;
  nlohmann::json config_answers = nlohmann::json::array();
  nlohmann::json frequency_response = nlohmann::json::array();
  uint64_t next_k = 0, recorded = 0, first_block = 0;
  Clock::time_point first_block_at{}, last_block_at{};
  int exit_code = kOk;
  std::string failure;
  auto last_progress = Clock::now(), last_status = Clock::now() - 1s, last_print = Clock::now();
  uint64_t status_k = 0;
  for (;;) {
    if (Clock::now() - last_status > 100ms) {
      messages::ComponentStatus s{};
      s.k = ++status_k;
      messages::SetText(s.name, "launcher");
      s.state = messages::ComponentState::kReady;
      status_out.Write(s);
      last_status = Clock::now();
    }
    messages::LoopSignals block;
    while (signals.Take(block) == transport::ReadStatus::kNew) {
      for (uint32_t i = 0; i < block.count; ++i) {
        if (record) record->Write({block.k + i, block.r[i], block.y[i], block.n[i], block.e[i], block.u[i], block.reset[i] != 0});
      }
      if (record) record->Flush();
      if (recorded == 0) first_block = block.count, first_block_at = Clock::now();
      recorded += block.count;
      next_k = block.k + block.count;
      last_progress = last_block_at = Clock::now();
    }
    messages::ComponentStatus s;
    while (statuses.Take(s) == transport::ReadStatus::kNew) {
      states[messages::Text(s.name)] = s.state;
      last_status_of[messages::Text(s.name)] = s;
    }
    messages::FrequencyResponse fr;
    while (responses.Take(fr) == transport::ReadStatus::kNew) {
      frequency_response.push_back({{"index", fr.index}, {"frequency_hz", fr.frequency_hz}, {"s", {fr.s_re, fr.s_im}},
                                    {"t", {fr.t_re, fr.t_im}}, {"l", {fr.l_re, fr.l_im}}, {"coherence", fr.coherence}});
      if (!o.json || o.progress) {
        std::cerr << "crest launch: line " << fr.index << " at " << fr.frequency_hz << " Hz: |T| "
                  << 20.0 * std::log10(std::hypot(fr.t_re, fr.t_im)) << " dB, coherence " << fr.coherence << "\n";
      }
    }
    messages::ConfigStatus a;
    while (answers.Take(a) == transport::ReadStatus::kNew) {
      config_answers.push_back({{"config_id", a.config_id}, {"accepted", a.state == messages::ConfigState::kAccepted}, {"applied_at_k", a.applied_at_k},
                                {"reason", messages::Text(a.reason)}});
      if (!o.json) {
        std::cerr << "crest launch: configuration " << a.config_id << (a.state == messages::ConfigState::kAccepted ? " applied at sample " + std::to_string(a.applied_at_k)
                                                                                   : " refused: " + messages::Text(a.reason)) << "\n";
      }
    }
    for (Child& c : children) {
      if (c.exited) continue;
      int status = 0;
      if (waitpid(c.pid, &status, WNOHANG) == c.pid) {
        c.exited = true;
        c.status = status;
        if (failure.empty()) {
          failure = "process " + c.name + " died before the run finished (" + Describe(status) + ")";
          failed_at = Clock::now();
          if (!o.json) std::cerr << "\ncrest launch: " << failure << "\n";
        }
      }
    }
    // In realtime the others are left to react for a moment, as they would with no launcher (on
    // another host): the actuator's watchdog drives the safe value, the emulator records it.
    if (!failure.empty()) {
      exit_code = kFailure;
      if (spec.mode != transport::Mode::kRealtime || Clock::now() - failed_at > grace) break;
    }
    bool all_finished = !spec.Components().empty();
    for (const std::string& c : spec.Components()) {
      if (!host || std::none_of(host->processes.begin(), host->processes.end(), [&](const auto& p) {
            return std::find(p.components.begin(), p.components.end(), c) != p.components.end();
          }))
        continue;  // on another host: not ours to wait for
      all_finished = all_finished && states.count(c) && states[c] == messages::ComponentState::kFinished;
    }
    // Lockstep loses nothing, so every sample is waited for; in realtime the telemetry of an
    // overloaded host may drop blocks (the real-time path never waits for it): finished is the end.
    if (all_finished && (recorded >= samples || spec.mode == transport::Mode::kRealtime)) break;
    if (g_interrupted) {
      failure = "interrupted";
      exit_code = kFailure;
      break;
    }
    if (Clock::now() - last_progress > std::chrono::duration<double>(o.timeout_s)) {
      failure = "no progress for " + std::to_string(o.timeout_s) + " s (recorded " + std::to_string(recorded) + " of " +
                std::to_string(samples) + " samples)";
      exit_code = kFailure;
      break;
    }
    if ((!o.json || o.progress) && Clock::now() - last_print > 1s) {
      // Time left from the rate so far (lockstep runs as fast as the processes go).
      const double elapsed = std::chrono::duration<double>(Clock::now() - first_block_at).count();
      const double left = next_k > 0 ? elapsed * static_cast<double>(samples - std::min(next_k, samples)) / static_cast<double>(next_k) : 0.0;
      std::cerr << "crest launch: " << next_k << " / " << samples << " samples, " << static_cast<int>(100.0 * static_cast<double>(next_k) / static_cast<double>(samples))
                << " %" << (next_k > 0 ? ", about " + std::to_string(static_cast<int>(std::ceil(left))) + " s left" : std::string()) << "   \r"
                << std::flush;
      last_print = Clock::now();
    }
    std::this_thread::sleep_for(2ms);
  }
  if (record) record->Flush();
  // The identifier publishes its last lines just before it reports finished, on another topic:
  // give them a moment to arrive.
  for (const auto until = Clock::now() + 150ms; exit_code == kOk && Clock::now() < until;) {
    messages::FrequencyResponse fr;
    while (responses.Take(fr) == transport::ReadStatus::kNew) {
      frequency_response.push_back({{"index", fr.index}, {"frequency_hz", fr.frequency_hz}, {"s", {fr.s_re, fr.s_im}},
                                    {"t", {fr.t_re, fr.t_im}}, {"l", {fr.l_re, fr.l_im}}, {"coherence", fr.coherence}});
    }
    std::this_thread::sleep_for(5ms);
  }
  // Stop every process still running and wait for it.
  for (Child& c : children)
    if (!c.exited) kill(c.pid, SIGTERM);
  const auto stop_deadline = Clock::now() + 15s;
  for (Child& c : children) {
    while (!c.exited) {
      int status = 0;
      if (waitpid(c.pid, &status, WNOHANG) == c.pid) {
        c.exited = true;
        c.status = status;
      } else if (Clock::now() > stop_deadline) {
        kill(c.pid, SIGKILL);
      } else {
        std::this_thread::sleep_for(5ms);
      }
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  // The loop itself, from the first loop-signal block to the last (start-up and shutdown left out).
  const double run_s = std::chrono::duration<double>(last_block_at - first_block_at).count();
  const double run_rate = recorded > first_block && run_s > 0.0 ? static_cast<double>(recorded - first_block) / run_s : 0.0;
  nlohmann::json processes = nlohmann::json::array();
  for (const Child& c : children) {
    processes.push_back({{"name", c.name}, {"exit", Describe(c.status)}, {"ok", WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0}});
    if (exit_code == kOk && !(WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0)) {
      exit_code = kFailure;
      failure = "process " + c.name + " ended with " + Describe(c.status);
    }
  }
  // Each component's last status: samples, late and missed periods, gaps, step time, last error.
  nlohmann::json component_status = nlohmann::json::object();
  for (const auto& [name, st] : last_status_of) {
    if (name == "launcher") continue;
    component_status[name] = {{"samples", st.samples}, {"late", st.late}, {"missed_deadlines", st.missed_deadlines},
                              {"sequence_gaps", st.sequence_gaps}, {"invalid_dropped", st.invalid_dropped},
                              {"failed_writes", st.failed_writes}, {"step_time_max_us", st.step_time_max_us},
                              {"last_error", messages::Text(st.last_error)}};
  }
  const nlohmann::json summary = {{"deploy", o.deploy}, {"components", component_status}, {"mode", std::string(transport::ToString(spec.mode))},
                                  {"samples", samples}, {"recorded", recorded}, {"wall_s", wall},
                                  {"samples_per_s", static_cast<double>(recorded) / wall}, {"run_s", run_s},
                                  {"run_samples_per_s", run_rate},
                                  {"record", o.record}, {"processes", processes}, {"config_status", config_answers},
                                  {"frequency_response", frequency_response},
                                  {"ok", exit_code == kOk}, {"failure", failure.empty() ? nlohmann::json() : nlohmann::json(failure)}};
  if (o.json) {
    std::cout << summary.dump(2) << "\n";
  } else {
    std::cerr << "\n";
    if (recorded < samples && exit_code == kOk) {
      std::cout << "crest launch: warning: " << samples - recorded << " samples' loop signals did not reach the launcher (realtime telemetry is best effort under overload)\n";
    }
    std::cout << "crest launch " << o.deploy << ": " << recorded << " of " << samples << " samples in "
              << wall << " s (" << static_cast<int>(static_cast<double>(recorded) / wall) << " samples/s with start-up, "
              << static_cast<int>(run_rate) << " samples/s running)"
              << (o.record.empty() ? "" : ", record " + o.record) << "\n";
    for (const Child& c : children) std::cout << "  " << c.name << ": " << Describe(c.status) << "\n";
    if (!failure.empty()) {
      std::cout << "  FAILED: " << failure << "\n";
      // Where each component got to: in lockstep the one that stopped first is where the loop broke.
      for (const auto& [name, st] : last_status_of) {
        if (name == "launcher") continue;
        std::cout << "    " << name << ": " << st.samples << " samples, " << st.sequence_gaps << " sequence gaps, "
                  << st.invalid_dropped << " dropped, " << st.failed_writes << " failed writes" << (messages::Text(st.last_error).empty() ? "" : ", last error: " + messages::Text(st.last_error)) << "\n";
      }
    }
  }
  return exit_code;
}

}  // namespace

void AddLaunchCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<LaunchOptions>();
  CLI::App* cmd = app.add_subcommand("launch", "Start and supervise this host's processes of a deployment");
  cmd->add_option("deploy", o->deploy, "deploy file")->required();
  cmd->add_option("--host", o->host, "which host of the deploy file this is");
  cmd->add_option("--bus", o->bus, "bus for every process (fastdds, cyclonedds) or per process: name=bus,...");
  cmd->add_option("--params", o->params, "another parameter file per component: kind=file,...");
  cmd->add_flag("--progress", o->progress, "progress and identified lines on stderr, also with --json");
  cmd->add_option("--duration-s", o->duration_s, "run length (default: the deploy file's)");
  cmd->add_option("--record", o->record, "write the loop signals (k, r, y, n, e, u, reset) to this CSV");
  cmd->add_option("--domain", o->domain, "DDS domain id (overrides the deploy file)");
  cmd->add_option("--update", o->update, "a live controller update K:p=..,gamma=.. applied at sample K");
  cmd->add_flag("--allow-uncertified", o->allow_uncertified, "run uncertified controllers and updates (logged)");
  cmd->add_option("--run-dir", o->run_dir, "folder for files the components write");
  cmd->add_option("--timeout-s", o->timeout_s, "give up after this long without progress");
  cmd->add_flag("--json", o->json, "print a JSON summary");
  cmd->callback([o, exit_code] { *exit_code = Guard("launch", [&] { return RunLaunch(*o); }); });
}

}  // namespace crest::cli
