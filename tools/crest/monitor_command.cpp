// crest monitor DEPLOY.yaml [--host NAME] [--bus B] [--domain D] [--interval-s 0.5] [--duration-s
// T] [--json]
//
// A live view of a running deployment: every component's status (state, samples, rate, late
// samples, missed deadlines, sequence gaps, dropped input, step time, last error) as its processes
// publish it on component_status (10 Hz), redrawn in the terminal. It only listens: the run does
// not wait for it and cannot tell it is there. --duration-s stops after that long; --json prints
// the last status of each component instead of the table (for scripts).
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/cli.hpp"
#include "crest/observer.hpp"
#include "runtime/component.hpp"
#include "runtime/deploy.hpp"
#include "runtime/status_seal.hpp"

namespace crest::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct MonitorOptions {
  ObserverArgs run;
  double interval_s = 0.5;
  double duration_s = 0.0;
  bool json = false;
};

volatile std::sig_atomic_t g_stop = 0;
void OnStop(int) { g_stop = 1; }

struct Seen {
  messages::ComponentStatus status{};
  Clock::time_point at;
};

std::string Table(const std::map<std::string, Seen>& seen, const runtime::DeploySpec& spec) {
  std::ostringstream t;
  t << "crest monitor " << spec.file.string() << " (" << transport::ToString(spec.mode) << ", "
    << FormatNumber(spec.sample_rate_hz) << " Hz, domain " << spec.domain_id << ")\n\n"
    << std::left << std::setw(22) << "component" << std::setw(11) << "state" << std::right
    << std::setw(10) << "samples" << std::setw(10) << "rate Hz" << std::setw(8) << "late"
    << std::setw(9) << "missed" << std::setw(7) << "gaps" << std::setw(9) << "dropped"
    << std::setw(11) << "step us" << std::setw(11) << "max us"
    << "  last error\n";
  const auto now = Clock::now();
  for (const std::string& name : spec.Components()) {
    t << std::left << std::setw(22) << name;
    const auto it = seen.find(name);
    if (it == seen.end()) {
      t << "(not heard from)\n";
      continue;
    }
    const messages::ComponentStatus& s = it->second.status;
    const double age = std::chrono::duration<double>(now - it->second.at).count();
    t << std::setw(11) << (age > 1.0 ? "silent" : messages::ToString(s.state)) << std::right
      << std::setw(10) << s.samples << std::setw(10) << static_cast<int64_t>(s.rate_hz)
      << std::setw(8) << s.late << std::setw(9) << s.missed_deadlines << std::setw(7)
      << s.sequence_gaps << std::setw(9) << s.invalid_dropped << std::setw(11) << std::fixed
      << std::setprecision(1) << s.step_time_last_us << std::setw(11) << s.step_time_max_us
      << std::defaultfloat << "  " << messages::Text(s.last_error)
      << (age > 1.0 ? "  (last status " + FormatFixed(age, 1) + " s ago)" : "") << "\n";
  }
  return t.str();
}

int RunMonitor(const MonitorOptions& o) {
  if (!(o.interval_s > 0.0))
    throw InvalidSpec("--interval-s " + FormatNumber(o.interval_s) + ": must be positive");
  Observer run = JoinRun(o.run, "crest:monitor");
  const runtime::DeploySpec& spec = run.spec;
  auto statuses = run.bus->CreateSubscriber<messages::ComponentStatus>();
  runtime::StatusSeal seal(spec);  // what the run's processes said, nothing forged

  std::signal(SIGINT, OnStop);
  std::signal(SIGTERM, OnStop);
  std::map<std::string, Seen> seen;
  const auto start = Clock::now();
  auto next_draw = start;
  const bool terminal = isatty(1) && !o.json;
  while (!g_stop) {
    messages::ComponentStatus s;
    while (statuses.Take(s) == transport::ReadStatus::kNew) {
      const std::string name = messages::Text(s.name);
      if (seal.Admit(s) && name != "launcher") seen[name] = {s, Clock::now()};
    }
    const auto now = Clock::now();
    if (o.duration_s > 0.0 && now - start > std::chrono::duration<double>(o.duration_s)) break;
    if (!o.json && now >= next_draw) {
      std::cout << (terminal ? "\033[H\033[2J" : "") << Table(seen, spec) << (terminal ? "" : "\n")
                << std::flush;
      next_draw = now + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(o.interval_s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (o.json) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [name, v] : seen) {
      const messages::ComponentStatus& s = v.status;
      j[name] = {{"state", messages::ToString(s.state)},
                 {"samples", s.samples},
                 {"rate_hz", s.rate_hz},
                 {"late", s.late},
                 {"missed_deadlines", s.missed_deadlines},
                 {"sequence_gaps", s.sequence_gaps},
                 {"invalid_dropped", s.invalid_dropped},
                 {"failed_writes", s.failed_writes},
                 {"step_time_last_us", s.step_time_last_us},
                 {"step_time_max_us", s.step_time_max_us},
                 {"last_error", messages::Text(s.last_error)}};
    }
    std::cout << j.dump(2) << "\n";
  }
  return kOk;
}

}  // namespace

void AddMonitorCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<MonitorOptions>();
  CLI::App* cmd =
      app.add_subcommand("monitor", "Live status of every component of a running deployment");
  AddObserverOptions(cmd, o->run);
  cmd->add_option("--interval-s", o->interval_s, "redraw period")->check(Within(0.01, 3600));
  cmd->add_option("--duration-s", o->duration_s, "stop after this long (default: until Ctrl-C)")
      ->check(Positive(kMaxRunS));
  cmd->add_flag("--json", o->json,
                "print each component's last status as JSON at the end instead of the table");
  cmd->callback([o, exit_code] { *exit_code = Guard("monitor", [&] { return RunMonitor(*o); }); });
}

}  // namespace crest::cli
