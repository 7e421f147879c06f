#include "runtime/launcher.hpp"

#include <fcntl.h>
#include <pwd.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "io/record.hpp"
#include "io/strict_yaml.hpp"
#include "runtime/host.hpp"
#include "transport/topics.hpp"

namespace crest::runtime {
namespace {

using namespace std::chrono_literals;

std::atomic<Launcher*> g_running{nullptr};
void OnInterrupt(int) {
  if (Launcher* l = g_running.load()) l->Interrupt();
}

std::string Number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// The launcher joins the controller's DDS bus (any DDS bus when the controller's is memory).
std::string LauncherBus(const DeploySpec& spec) {
  if (const ProcessSpec* p = spec.ProcessOf("reset_controller"); p && p->bus != "memory")
    return p->bus;
  for (const HostSpec& h : spec.hosts)
    for (const ProcessSpec& p : h.processes)
      if (p.bus != "memory") return p.bus;
  return {};
}

nlohmann::json ResponseJson(const messages::FrequencyResponse& fr) {
  return {{"index", fr.index},       {"frequency_hz", fr.frequency_hz},
          {"s", {fr.s_re, fr.s_im}}, {"t", {fr.t_re, fr.t_im}},
          {"l", {fr.l_re, fr.l_im}}, {"coherence", fr.coherence}};
}

}  // namespace

void MergeStatus(messages::ComponentStatus& kept, const messages::ComponentStatus& s) {
  const messages::ComponentStatus before = kept;
  kept = s;
  for (auto [field, earlier] : {std::pair{&kept.samples, before.samples},
                                {&kept.late, before.late},
                                {&kept.missed_deadlines, before.missed_deadlines},
                                {&kept.sequence_gaps, before.sequence_gaps},
                                {&kept.invalid_dropped, before.invalid_dropped},
                                {&kept.failed_writes, before.failed_writes},
                                {&kept.window_dropped, before.window_dropped},
                                {&kept.bounds_dropped, before.bounds_dropped},
                                {&kept.trips, before.trips}})
    *field = std::max(*field, earlier);
  if (before.state == messages::ComponentState::kFailed) {
    kept.state = before.state;
    kept.last_error = before.last_error;
  } else if (messages::Text(kept.last_error).empty()) {
    kept.last_error = before.last_error;
  }
}

namespace {

// Every counter that makes a run not ok, named with its component; "" when none is set.
std::string DroppedOrTripped(const LaunchSummary& s) {
  std::string what;
  for (const auto& [name, st] : s.components) {
    const std::pair<const char*, uint64_t> counters[] = {{"trips", st.trips},
                                                         {"window_dropped", st.window_dropped},
                                                         {"bounds_dropped", st.bounds_dropped},
                                                         {"invalid_dropped", st.invalid_dropped}};
    for (const auto& [counter, n] : counters)
      if (n > 0)
        what += (what.empty() ? "" : ", ") + name + " " + counter + " " + std::to_string(n);
  }
  return what.empty() ? what : "samples were dropped or the stage tripped: " + what;
}

// The CPU each thread (by process and name) used between two snapshots; a thread name first seen
// in the later one started in between, all of its time is inside.
std::vector<ProcessSupervisor::ThreadCpu> ThreadCpuBetween(
    const std::vector<ProcessSupervisor::ThreadCpu>& first,
    std::vector<ProcessSupervisor::ThreadCpu> last) {
  for (ProcessSupervisor::ThreadCpu& t : last) {
    for (const ProcessSupervisor::ThreadCpu& f : first) {
      if (f.process != t.process || f.thread != t.thread) continue;
      t.cpu_s = std::max(0.0, t.cpu_s - f.cpu_s);
      t.switches = t.switches > f.switches ? t.switches - f.switches : 0;
    }
  }
  return last;
}

nlohmann::json ThreadsJson(const LaunchSummary& s) {
  if (s.running_threads_samples == 0) return nullptr;
  const double n = static_cast<double>(s.running_threads_samples);
  nlohmann::json threads = nlohmann::json::array();
  for (const ProcessSupervisor::ThreadCpu& t : s.running_threads)
    threads.push_back({{"process", t.process},
                       {"thread", t.thread},
                       {"threads", t.threads},
                       {"cpu_us_per_sample", 1e6 * t.cpu_s / n},
                       {"switches_per_sample", static_cast<double>(t.switches) / n}});
  return {{"samples", s.running_threads_samples}, {"threads", threads}};
}

}  // namespace

nlohmann::json ToJson(const LaunchSummary& s) {
  nlohmann::json processes = nlohmann::json::array();
  for (const ProcessSupervisor::Child& c : s.processes)
    processes.push_back({{"name", c.name},
                         {"exit", DescribeExit(c.status)},
                         {"ok", ExitedCleanly(c.status)},
                         {"cpu_s", c.cpu_s}});
  nlohmann::json components = nlohmann::json::object();
  for (const auto& [name, st] : s.components) {
    components[name] = {{"samples", st.samples},
                        {"late", st.late},
                        {"missed_deadlines", st.missed_deadlines},
                        {"sequence_gaps", st.sequence_gaps},
                        {"invalid_dropped", st.invalid_dropped},
                        {"failed_writes", st.failed_writes},
                        {"window_dropped", st.window_dropped},
                        {"bounds_dropped", st.bounds_dropped},
                        {"trips", st.trips},
                        {"step_time_max_us", st.step_time_max_us},
                        {"last_error", messages::Text(st.last_error)}};
  }
  nlohmann::json answers = nlohmann::json::array();
  for (const messages::ConfigStatus& a : s.config_status) {
    answers.push_back({{"config_id", a.config_id},
                       {"accepted", a.state == messages::ConfigState::kAccepted},
                       {"applied_at_k", a.applied_at_k},
                       {"reason", messages::Text(a.reason)}});
  }
  nlohmann::json responses = nlohmann::json::array();
  for (const messages::FrequencyResponse& fr : s.frequency_response)
    responses.push_back(ResponseJson(fr));
  return {{"deploy", s.deploy},
          {"components", components},
          {"mode", std::string(transport::ToString(s.mode))},
          {"samples", s.samples},
          {"recorded", s.recorded},
          {"wall_s", s.wall_s},
          {"samples_per_s", static_cast<double>(s.recorded) / s.wall_s},
          {"run_s", s.run_s},
          {"run_samples_per_s", s.run_samples_per_s},
          {"cpu_s", s.cpu_s()},
          {"cpu_us_per_sample",
           s.recorded > 0 ? nlohmann::json(1e6 * s.cpu_s() / static_cast<double>(s.recorded))
                          : nlohmann::json()},
          {"running_cpu_s", s.running_cpu_s},
          {"running_cpu_us_per_sample",
           s.running_samples > 0
               ? nlohmann::json(1e6 * s.running_cpu_s / static_cast<double>(s.running_samples))
               : nlohmann::json()},
          {"running_cpu_by_thread", ThreadsJson(s)},
          {"record", s.record.string()},
          {"run", s.run_tag},
          {"partition", s.partition},
          {"certificate", s.certificate},
          {"warnings", s.warnings},
          {"processes", processes},
          {"config_status", answers},
          {"frequency_response", responses},
          {"ok", s.ok()},
          {"failure", s.failure.empty() ? nlohmann::json() : nlohmann::json(s.failure)}};
}

Launcher::Launcher(DeploySpec spec, LaunchOptions options, LaunchEvents events)
    : spec_(std::move(spec)), o_(std::move(options)), events_(std::move(events)) {
  if (!o_.host.empty()) {
    host_ = spec_.FindHost(o_.host);
    if (!host_) throw InvalidSpec("--host " + o_.host + ": no such host in " + o_.deploy.string());
  } else if (spec_.hosts.size() == 1) {
    host_ = &spec_.hosts.front();
  } else {
    std::string names;
    for (const HostSpec& h : spec_.hosts) names += (names.empty() ? "" : ", ") + h.name;
    throw InvalidSpec(o_.deploy.string() + " has several hosts (" + names +
                      "): say which with --host");
  }
  if (LauncherBus(spec_).empty()) {
    throw InvalidSpec(
        o_.deploy.string() +
        ": crest launch needs a DDS bus to observe the run (every process uses memory)");
  }
  if (const std::string problem = transport::LocalInterfaceProblem(host_->network.interface);
      !problem.empty()) {
    const std::string key = host_->network_key + ".interface";
    throw InvalidSpec(key, spec_.source.Locate(key, key + " = " + problem));
  }
  if (o_.duration_s <= 0.0) o_.duration_s = spec_.duration_s;
  samples_ = spec_.Samples(o_.duration_s);
  if (o_.config) RequireConfigurationHost(spec_, host_, "--update", "give --update there");
  if (o_.config && o_.config->k >= samples_) {
    throw InvalidSpec("--update: sample " + std::to_string(o_.config->k) + " is past the run's " +
                      std::to_string(samples_));
  }
  if (o_.executable.empty()) o_.executable = SelfExecutable();
  summary_.deploy = o_.deploy.string();
  summary_.run_tag = spec_.run_id.empty() ? "" : RunTag(spec_.run_id);
  summary_.partition = spec_.DdsPartition();
  seal_ = StatusSeal(spec_);
  ClaimRunDir();
  summary_.certificate = o_.certificate;
  summary_.warnings = o_.warnings;
  summary_.mode = spec_.mode;
  summary_.samples = samples_;
  summary_.record = o_.record;
}

// run_dir/launch.json marks the folder as a run's from its start (its summary replaces it at the
// end): a second launch into the folder is refused, even one started at the same moment (the file
// is created exclusively), so no component of another run rewrites this one's files (issue 35,
// finding 6: a second launch replaced emulator_record.csv, 4001 rows by 801, with exit 0).
void Launcher::ClaimRunDir() {
  std::error_code ec;
  std::filesystem::create_directories(o_.run_dir, ec);
  const std::filesystem::path file = o_.run_dir / "launch.json";
  const std::string text = nlohmann::json{{"deploy", o_.deploy.string()},
                                          {"host", o_.host},
                                          {"run", summary_.run_tag},
                                          {"partition", summary_.partition},
                                          {"state", "running"}}
                               .dump(2) +
                           "\n";
  if (o_.force) {
    io::WriteFileAtomically(file, text);
    return;
  }
  if (!io::CreateNewFile(file, text))
    throw InvalidSpec("--run-dir " + o_.run_dir.string() +
                      " holds an earlier run (launch.json); it is kept (--force overwrites it)");
}

std::string OperatorName() {
  std::string user = "uid " + std::to_string(::getuid());
  if (const passwd* pw = ::getpwuid(::getuid()); pw && pw->pw_name) user = pw->pw_name;
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) std::snprintf(host, sizeof host, "unknown");
  return (user + "@" + host).substr(0, messages::kNameLength - 32);
}

Launcher::~Launcher() {
  Launcher* self = this;
  g_running.compare_exchange_strong(self, nullptr);
}

// A launcher given a run id another launcher may have: for the lease and a little more (statuses
// come 10 a second, sealed), it listens before it starts anything; when this host's part of the
// run is heard running already (its launcher, or a process of this host), it is refused with
// nothing started and nothing of the run disturbed (issue 37, item 4: a second stage launcher
// started by mistake was refused, but the run already going failed too, "process emulator died").
void Launcher::RefuseASecondLauncherForThisHost() {
  std::set<std::string> ours{LauncherProcess(host_->name)};
  for (const ProcessSpec& p : host_->processes) ours.insert(p.name);
  std::set<std::string> heard;
  for (const auto until = Clock::now() + kPeerLease + 300ms; Clock::now() < until;) {
    messages::ComponentStatus s;
    while (statuses_.Take(s) == transport::ReadStatus::kNew)
      if (seal_.Admit(s) && ours.count(seal_.last_speaker())) heard.insert(seal_.last_speaker());
    std::this_thread::sleep_for(10ms);
  }
  seal_ = StatusSeal(spec_);  // what was heard here is not this run's judgement
  if (heard.empty()) return;
  std::error_code ec;
  std::filesystem::remove(o_.run_dir / "launch.json", ec);  // this launcher's claim, not a run
  throw InvalidSpec("host " + host_->name + "'s part of run " + summary_.run_tag +
                    " is already running (heard from " +
                    Joined(std::vector<std::string>(heard.begin(), heard.end())) +
                    "): a second launcher for one host is refused, and nothing was started; "
                    "the run going on is left alone (to run this host again, stop that one, or "
                    "give every host a new " +
                    kRunIdVariable + ")");
}

void Launcher::Start() {
  transport::BusOptions bus = BusOptionsFor(spec_, *host_, "crest:launcher", security::kOperator);
  bus.backend = LauncherBus(spec_);
  bus_ = transport::Bus::Create(bus);
  statuses_ = bus_->CreateSubscriber<messages::ComponentStatus>();
  if (o_.run_id_given) RefuseASecondLauncherForThisHost();
  signals_ = bus_->CreateSubscriber<messages::LoopSignals>();
  // The record is taken from the deployment's writer of loop signals alone: a writer is heard only
  // once its link probe came (the controller's come before the run), and from the first block no
  // other is (issue 35, finding 6: forged blocks replaced 5200 rows of the record).
  signals_.gate()->RequireProbes();
  for (const std::string& c : spec_.Components())
    if (spec_.catalog.Get(c).Publishes(topics::kLoopSignals)) ++signal_writers_;
  answers_ = bus_->CreateSubscriber<messages::ConfigStatus>();
  responses_ = bus_->CreateSubscriber<messages::FrequencyResponse>();
  status_out_ = bus_->CreatePublisher<messages::ComponentStatus>();
  if (ConfigurationHost(spec_) == host_)
    config_out_ = bus_->CreatePublisher<messages::ControllerConfig>();
  // The writer of controller updates (--update, the scope's tuning), the configuration host's
  // launcher alone, makes itself known before the run even when it has nothing to say: a probe,
  // which the controller's gate takes as this writer's proof and drops (TRANSIENT_LOCAL: a
  // controller that joins later has it too). The controller starts only once it has heard it, and
  // from the start admits that writer alone: a participant that joins later and publishes an
  // update is never heard (issue 35, finding 1: before, the first writer heard filled the
  // launcher's place). One writer: the topic keeps one sample (KEEP_LAST 1, one instance) at the
  // reader, so a second launcher's probe could displace the first's, or its --update.
  if (config_out_) {
    if (o_.config) {
      messages::ControllerConfig update = *o_.config;
      messages::SetText(update.origin, OperatorName() + ", crest launch --update");
      config_out_.Write(update);
    } else {
      messages::ControllerConfig probe;
      probe.k = transport::kProbeIndex;
      config_out_.Write(probe);
    }
  }
  if (!o_.record.empty())
    record_ = std::make_unique<io::RecordWriter>(o_.record, spec_.sample_rate_hz, o_.force);

  start_ = last_progress_ = last_print_ = Clock::now();
  last_status_ = start_ - 1s;
  for (const ProcessSpec& p : host_->processes) {
    std::vector<std::string> args{o_.executable.string(),
                                  "process",
                                  o_.deploy.string(),
                                  "--process",
                                  p.name,
                                  "--domain",
                                  std::to_string(spec_.domain_id),
                                  "--duration-s",
                                  Number(o_.duration_s),
                                  "--with-launcher",
                                  "--run-dir",
                                  o_.run_dir.string()};
    if (!o_.bus.empty()) args.insert(args.end(), {"--bus", o_.bus});
    if (!o_.params.empty()) args.insert(args.end(), {"--params", o_.params});
    if (o_.rate_hz > 0.0) args.insert(args.end(), {"--rate-hz", Number(o_.rate_hz)});
    if (!o_.security.empty()) args.insert(args.end(), {"--security", o_.security.string()});
    if (o_.allow_uncertified) args.push_back("--allow-uncertified");
    if (o_.config && std::find(p.components.begin(), p.components.end(), "reset_controller") !=
                         p.components.end())
      args.push_back("--expect-config");
    std::error_code ec;
    std::filesystem::remove(ProcessFailureFile(o_.run_dir, p.name), ec);  // an earlier run's
    // The run id in the environment, where only this user sees it (not in argv: ps shows that).
    processes_.Start(
        p.name, args, o_.process_log.empty() ? std::nullopt : std::optional(o_.process_log),
        {std::string(kRunIdVariable) + (spec_.run_id.empty() ? "" : "=" + spec_.run_id)});
  }
}

void Launcher::TakeTelemetry() {
  messages::LoopSignals block;
  while (signals_.Take(block) == transport::ReadStatus::kNew) {
    if (!signals_limited_) {  // the first block: the writers heard are those of the run
      signals_limited_ = true;
      stray_signal_writers_ = std::max(0, signals_.gate()->heard() - signal_writers_);
      signals_.gate()->Limit(signal_writers_);
    }
    if (record_) {
      for (uint32_t i = 0; i < block.count; ++i)
        record_->Write({block.k + i, block.r[i], block.y[i], block.n[i], block.e[i], block.u[i],
                        block.reset[i] != 0});
      record_->Flush();
    }
    if (events_.signals) events_.signals(block);
    if (summary_.recorded == 0) first_block_ = block.count, first_block_at_ = Clock::now();
    summary_.recorded += block.count;
    if (!stopping_) {
      // (five clock reads a block: the launcher's cost, off the loop)
      (summary_.recorded == first_block_ ? cpu_at_first_block_ : cpu_at_last_block_) =
          processes_.RunningCpuS();
      recorded_at_last_block_ = summary_.recorded;
      if (summary_.recorded == first_block_ || Clock::now() - threads_at_ >= 500ms) {
        (summary_.recorded == first_block_ ? threads_at_first_block_ : threads_at_last_) =
            processes_.RunningThreadCpu();
        if (summary_.recorded != first_block_) recorded_at_threads_ = summary_.recorded;
        threads_at_ = Clock::now();
      }
    }
    next_k_ = block.k + block.count;
    last_progress_ = last_block_at_ = Clock::now();
  }
  messages::ComponentStatus s;
  while (statuses_.Take(s) == transport::ReadStatus::kNew) {
    if (!seal_.Admit(s)) continue;  // not said by the process it names: counted, never believed
    if (messages::Text(s.name) != "launcher") {
      const auto [it, fresh] = summary_.components.emplace(messages::Text(s.name), s);
      if (!fresh) MergeStatus(it->second, s);
    }
    if (events_.status) events_.status(s);
  }
  messages::FrequencyResponse fr;
  while (responses_.Take(fr) == transport::ReadStatus::kNew) {
    summary_.frequency_response.push_back(fr);
    if (events_.response) events_.response(fr);
  }
  messages::ConfigStatus a;
  while (answers_.Take(a) == transport::ReadStatus::kNew) {
    summary_.config_status.push_back(a);
    if (events_.answer) events_.answer(a);
  }
}

// Before the first block: why the clock did not start. The components never heard from their own
// processes (a host that is not there, or statuses not sealed as theirs), with where the deployment
// places them, and those heard but not running yet.
std::string Launcher::NotRunning() const {
  if (summary_.recorded > 0) return "";
  std::vector<std::string> unheard, waiting;
  for (const std::string& c : spec_.Components()) {
    const auto it = summary_.components.find(c);
    if (it == summary_.components.end())
      unheard.push_back(Placement(spec_, c));
    else if (it->second.state < messages::ComponentState::kRunning)
      waiting.push_back(c + " (" + messages::ToString(it->second.state) + ")");
  }
  if (unheard.empty() && waiting.empty()) return "";
  std::string why = "; the clock never started:";
  if (!unheard.empty()) why += " never heard from its own process: " + Joined(unheard);
  if (!waiting.empty())
    why += std::string(unheard.empty() ? "" : ";") + " not running: " + Joined(waiting);
  return why;
}

// Once the clock ran: where the loop waits (issue 35, finding 10: a stopped reliable reader stalled
// lockstep at 118000 of 120000 with "no progress" and no cause). The processes the kernel holds
// stopped, and the component furthest behind by its own count, which the others wait for.
std::string Launcher::Stalled() const {
  if (summary_.recorded == 0) return "";
  std::string why;
  if (const std::vector<std::string> stopped = processes_.Stopped(); !stopped.empty())
    why += "; stopped (SIGSTOP or a debugger): process " + Joined(stopped, ", process ");
  const messages::ComponentStatus* behind = nullptr;
  std::string name;
  for (const auto& [c, st] : summary_.components)
    if (!behind || st.samples < behind->samples) behind = &st, name = c;
  if (behind) {
    const ProcessSpec* p = spec_.ProcessOf(name);
    why += "; furthest behind: " + name + " at sample " + std::to_string(behind->samples) +
           (p ? " (process " + p->name + ")" : "");
  }
  return why;
}

bool Launcher::AllFinished() const {
  bool all = !spec_.Components().empty();
  for (const ProcessSpec& p : host_->processes) {
    for (const std::string& c : p.components) {  // on other hosts: not ours to wait for
      const auto it = summary_.components.find(c);
      // Finished with the run's samples behind it (a component counts from 0 to samples - 1 or
      // samples): a status that says finished early is not the end of the run.
      all = all && it != summary_.components.end() &&
            it->second.state == messages::ComponentState::kFinished &&
            it->second.samples + 1 >= samples_;
    }
  }
  return all;
}

// A process that ended before the run did: why, in the words of the component that failed when
// its last status said so (a stage that tripped, a watchdog), else how the process ended.
std::string Launcher::ProcessFailure(const std::string& process, int status) const {
  for (const ProcessSpec& p : host_->processes) {
    if (p.name != process) continue;
    for (const std::string& c : p.components) {
      const auto it = summary_.components.find(c);
      if (it == summary_.components.end() || it->second.state != messages::ComponentState::kFailed)
        continue;
      const std::string why = messages::Text(it->second.last_error);
      return "process " + process + " stopped before the run finished (" + DescribeExit(status) +
             "): " + c + " failed" + (why.empty() ? "" : ": " + why);
    }
  }
  // One that could not be configured says why (runtime/host.hpp).
  std::ifstream error(ProcessFailureFile(o_.run_dir, process));
  std::string why;
  std::getline(error, why);
  if (!why.empty())
    return "process " + process + " could not start (" + DescribeExit(status) + "): " + why;
  return "process " + process + " died before the run finished (" + DescribeExit(status) + ")";
}

bool Launcher::Poll() {
  if (Clock::now() - last_status_ > 100ms) {
    messages::ComponentStatus s{};
    s.k = ++status_k_;
    messages::SetText(s.name, "launcher");
    // Ready once the recorder's link is proven (the probe of each writer of loop signals heard):
    // the processes start the clock only then, so the record has every sample from the first.
    // (Secured across hosts, the start once passed before the recorder's secure match was whole
    // and the record lacked samples 0 to 3899: issue 37, item 3.)
    s.state = signal_writers_ == 0 || signals_.gate()->heard() >= signal_writers_
                  ? messages::ComponentState::kReady
                  : messages::ComponentState::kConfigured;
    seal_.Seal(s, LauncherProcess(host_->name));
    status_out_.Write(s);
    last_status_ = Clock::now();
  }
  TakeTelemetry();
  while (events_.outgoing && config_out_) {
    std::optional<messages::ControllerConfig> c = events_.outgoing();
    if (!c) break;
    messages::SetText(c->origin, OperatorName() + ", the scope's tuning");
    config_out_.Write(*c);
  }
  for (const size_t i : processes_.Poll()) {
    if (!summary_.failure.empty()) continue;
    const ProcessSupervisor::Child& c = processes_.children()[i];
    summary_.failure = ProcessFailure(c.name, c.status);
    failed_at_ = Clock::now();
    if (events_.failure) events_.failure(summary_.failure);
  }
  // In realtime the others are left to react for a moment, as they would with no launcher (on
  // another host): the actuator's watchdog drives the safe value, the emulator records it.
  if (!summary_.failure.empty())
    return spec_.mode == transport::Mode::kRealtime &&
           Clock::now() - failed_at_ <= o_.failure_grace;
  // Lockstep loses nothing, so every sample is waited for; in realtime the telemetry of an
  // overloaded host may drop blocks (the real-time path never waits for it): finished is the end.
  if (AllFinished() && (summary_.recorded >= samples_ || spec_.mode == transport::Mode::kRealtime))
    return false;
  if (interrupted_) {
    summary_.failure = "interrupted";
    return false;
  }
  if (Clock::now() - last_progress_ > std::chrono::duration<double>(o_.timeout_s)) {
    summary_.failure = "no progress for " + FormatNumber(o_.timeout_s) + " s (recorded " +
                       std::to_string(summary_.recorded) + " of " + std::to_string(samples_) +
                       " samples)" + NotRunning() + Stalled();
    return false;
  }
  if (events_.progress && Clock::now() - last_print_ > 1s) {
    // Time left from the rate so far (lockstep runs as fast as the processes go).
    const double elapsed = std::chrono::duration<double>(Clock::now() - first_block_at_).count();
    const double left =
        next_k_ > 0 ? elapsed * static_cast<double>(samples_ - std::min(next_k_, samples_)) /
                          static_cast<double>(next_k_)
                    : 0.0;
    events_.progress(next_k_, samples_, left);
    last_print_ = Clock::now();
  }
  return true;
}

LaunchSummary Launcher::Stop() {
  if (record_) record_->Flush();
  // The identifier publishes its last lines just before it reports finished, on another topic:
  // give them a moment to arrive.
  for (const auto until = Clock::now() + 150ms; summary_.ok() && bus_ && Clock::now() < until;) {
    messages::FrequencyResponse fr;
    while (responses_.Take(fr) == transport::ReadStatus::kNew) {
      summary_.frequency_response.push_back(fr);
      if (events_.response) events_.response(fr);
    }
    std::this_thread::sleep_for(5ms);
  }
  stopping_ = true;
  processes_.StopAll(15s);
  // What the processes published as they stopped (the controller's last, partial block).
  const Clock::time_point last_block_at = last_block_at_;  // the run's rate: blocks while running
  for (auto quiet = Clock::now() + 100ms; bus_ && Clock::now() < quiet;) {
    const uint64_t before = summary_.recorded;
    TakeTelemetry();
    if (summary_.recorded != before) quiet = Clock::now() + 100ms;
    std::this_thread::sleep_for(5ms);
  }
  last_block_at_ = last_block_at;
  // The loop's telemetry reached the end of the run (from the deployment's writer alone): else the
  // run ended early, on statuses that said finished before the loop was (realtime ends on them;
  // lockstep waits for every sample). Realtime telemetry may lose a block or two on a loaded host.
  const uint64_t allowance = std::max<uint64_t>(10 * messages::kLoopBlockSamples, samples_ / 100);
  if (summary_.ok() && spec_.mode == transport::Mode::kRealtime && signal_writers_ > 0 &&
      next_k_ + allowance < samples_)
    summary_.failure = "the run ended at sample " + std::to_string(next_k_) + " of " +
                       std::to_string(samples_) +
                       ": its components said finished before the loop was (a status not theirs?)";
  // Blocks from outside the deployment were dropped, or a stray writer proved its link before the
  // run: the record is the deployment's own, but the run was not alone; it fails, .partial.
  const uint64_t foreign = signals_.stats().foreign_dropped;
  if (summary_.ok() && (foreign > 0 || stray_signal_writers_ > 0))
    summary_.failure = "loop_signals: " + std::to_string(foreign) +
                       " blocks from writers outside the deployment dropped, " +
                       std::to_string(stray_signal_writers_) +
                       " stray writers heard before the run: another participant writes the "
                       "run's telemetry (the record keeps the deployment's blocks alone, .partial)";
  // Statuses not sealed by the process they name were dropped: someone else on the run's partition
  // tried to speak for its components (issue 35, findings 3 and 4). Nothing of theirs counted; the
  // run was not alone, and says so.
  if (summary_.ok() && seal_.refused() > 0)
    summary_.failure = "component_status: " + std::to_string(seal_.refused()) +
                       " statuses not sealed by the process they name were dropped (claiming " +
                       Joined(seal_.refused_names()) +
                       "): another participant on the run's partition speaks for its components";
  // A whole record (the run ended, or was stopped on request) takes its name; a failed run's rows
  // stay in the .partial file and an earlier record at the name is left as it was.
  if (record_) {
    if (summary_.ok() || summary_.failure == "interrupted") {
      try {
        summary_.record = record_->Commit();
      } catch (const InvalidSpec& e) {  // a write error (a full disk): the run is not whole
        summary_.failure = e.what();
        summary_.record = record_->partial_path();
      }
    } else {
      record_->Flush();
      summary_.record = record_->partial_path();
    }
  }
  summary_.wall_s = std::chrono::duration<double>(Clock::now() - start_).count();
  summary_.run_s = std::chrono::duration<double>(last_block_at_ - first_block_at_).count();
  summary_.run_samples_per_s =
      summary_.recorded > first_block_ && summary_.run_s > 0.0
          ? static_cast<double>(summary_.recorded - first_block_) / summary_.run_s
          : 0.0;
  summary_.processes = processes_.children();
  if (recorded_at_last_block_ > first_block_ && cpu_at_last_block_ > cpu_at_first_block_) {
    summary_.running_cpu_s = cpu_at_last_block_ - cpu_at_first_block_;
    summary_.running_samples = recorded_at_last_block_ - first_block_;
  }
  if (recorded_at_threads_ > first_block_) {
    summary_.running_threads = ThreadCpuBetween(threads_at_first_block_, threads_at_last_);
    summary_.running_threads_samples = recorded_at_threads_ - first_block_;
  }
  for (const ProcessSupervisor::Child& c : summary_.processes) {
    if (summary_.ok() && !ExitedCleanly(c.status))
      summary_.failure = "process " + c.name + " ended with " + DescribeExit(c.status);
  }
  if (summary_.ok()) summary_.failure = DroppedOrTripped(summary_);
  if (summary_.ok() && o_.uncertified)
    summary_.failure = "the controller ran uncertified (--allow-uncertified)";
  return summary_;
}

LaunchSummary RunLaunch(DeploySpec spec, LaunchOptions options, LaunchEvents events) {
  Launcher launcher(std::move(spec), std::move(options), std::move(events));
  struct sigaction sa {
  }, old_int{}, old_term{};
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  g_running.store(&launcher);
  launcher.Start();
  while (launcher.Poll()) std::this_thread::sleep_for(2ms);
  LaunchSummary summary = launcher.Stop();
  g_running.store(nullptr);
  try {  // the run's summary in its folder, in place of the start's marker
    io::WriteFileAtomically(launcher.run_dir() / "launch.json", ToJson(summary).dump(2) + "\n");
  } catch (const InvalidSpec& e) {
    if (summary.ok()) summary.failure = e.what();  // a run whose summary is lost is not ok
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  return summary;
}

}  // namespace crest::runtime
