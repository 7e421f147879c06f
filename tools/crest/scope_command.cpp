// crest scope DEPLOY.yaml --listen 127.0.0.1:PORT [--host NAME] [--bus B] [--domain D]
//   [--run-id ID] [--security DIR] [--duration-s T]
//
// The live scope on a deployment that is already running: joins its domain as a reader of the
// telemetry (loop signals, component status, frequency response, configuration answers) and serves
// the page (scope::LiveScope). It writes nothing, so it cannot tune: the controller takes changes
// from the launcher's writer alone (crest launch --scope tunes). The run cannot tell it is there.
// With security on it joins as the operator.
#include <atomic>
#include <csignal>
#include <iostream>

#include "crest/cli.hpp"
#include "crest/observer.hpp"
#include "scope/live_scope.hpp"

namespace crest::cli {
namespace {

struct ScopeOptions {
  ObserverArgs run;
  std::string listen;
  double duration_s = 0.0;
};

std::atomic<bool> g_stop{false};
void OnStop(int) { g_stop.store(true); }

int RunScope(const ScopeOptions& o) {
  Observer run = JoinRun(o.run, "crest:scope");
  scope::LiveScope live(run.spec, o.listen, /*tuning=*/false);
  std::cerr << "crest scope: " << live.url() << " (Ctrl-C stops)" << std::endl;
  std::signal(SIGINT, OnStop);
  std::signal(SIGTERM, OnStop);
  live.Attach(*run.bus, g_stop, o.duration_s);
  return kOk;
}

}  // namespace

void AddScopeCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<ScopeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "scope",
      "Serve the live scope (signals, frequency response, status, tuning) of a running "
      "deployment to a browser");
  AddObserverOptions(cmd, o->run);
  cmd->add_option("--listen", o->listen, "where to serve: 127.0.0.1:PORT (0: any free port)")
      ->required();
  cmd->add_option("--duration-s", o->duration_s, "stop after this long (default: until Ctrl-C)")
      ->check(Positive(kMaxRunS));
  cmd->callback([o, exit_code] { *exit_code = Guard("scope", [&] { return RunScope(*o); }); });
}

}  // namespace crest::cli
