// crest launch DEPLOY.yaml [--host NAME] [--bus B] [--duration-s T] [--record FILE.csv] ...
//
// Checks the whole deployment (every parameter file, the controller's certificate) before starting
// anything, starts this host's processes, waits for every component (the clock owner starts the
// run once all are ready), records the loop signals as they arrive, and stops everything cleanly
// (runtime::Launcher). A process that dies is named with its exit status; the others are stopped
// (the actuator goes to its safe value) and crest launch exits non-zero, keeping everything
// recorded up to then.
#include <iostream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/cli.hpp"
#include "registry/launch.hpp"
#include "runtime/status_seal.hpp"
#include "scope/live_scope.hpp"

namespace crest::cli {
namespace {

struct LaunchCommandOptions {
  components::LaunchArgs args;
  bool progress = false;
  bool json = false;
  std::string scope;  // --scope 127.0.0.1:PORT
  bool tune = false;  // --tune: the scope's tuning panel, with this run's token
};

void PrintSummary(const runtime::LaunchSummary& s) {
  std::cerr << "\n";
  if (s.recorded < s.samples && s.ok()) {
    std::cout << "crest launch: warning: " << s.samples - s.recorded
              << " samples' loop signals did not reach the launcher (realtime telemetry is best "
                 "effort under overload)\n";
  }
  std::cout << "crest launch " << s.deploy << ": " << s.recorded << " of " << s.samples
            << " samples in " << s.wall_s << " s ("
            << static_cast<int>(static_cast<double>(s.recorded) / s.wall_s)
            << " samples/s with start-up, " << static_cast<int>(s.run_samples_per_s)
            << " samples/s running)" << (s.record.empty() ? "" : ", record " + s.record.string())
            << (s.run_tag.empty() ? "" : ", run " + s.run_tag) << "\n";
  if (!s.certificate.empty()) std::cout << "  certificate: " << s.certificate << "\n";
  for (const std::string& w : s.warnings) std::cout << "  warning: " << w << "\n";
  if (s.recorded > 0)
    std::cout << "  CPU: " << FormatNumber(s.cpu_s()) << " s over " << s.processes.size()
              << " processes, " << FormatFixed(1e6 * s.cpu_s() / static_cast<double>(s.recorded), 2)
              << " us a sample (start-up and discovery included)"
              << (s.running_samples > 0
                      ? "; while running " +
                            FormatFixed(
                                1e6 * s.running_cpu_s / static_cast<double>(s.running_samples), 2) +
                            " us a sample"
                      : std::string())
              << "\n";
  for (const auto& c : s.processes)
    std::cout << "  " << c.name << ": " << runtime::DescribeExit(c.status) << "\n";
  if (s.ok()) return;
  std::cout << "  FAILED: " << s.failure << "\n";
  // Where each component got to: in lockstep the one that stopped first is where the loop broke.
  for (const auto& [name, st] : s.components) {
    const std::string error = messages::Text(st.last_error);
    std::cout << "    " << name << ": " << st.samples << " samples, " << st.sequence_gaps
              << " sequence gaps, " << st.invalid_dropped << " dropped, " << st.failed_writes
              << " failed writes" << (error.empty() ? "" : ", last error: " + error) << "\n";
  }
}

int RunLaunchCommand(const LaunchCommandOptions& o) {
  components::PreparedLaunch p = components::PrepareLaunch(o.args);
  for (const std::string& w : p.options.warnings)
    std::cerr << "crest launch: warning: " << w << "\n";
  runtime::LaunchEvents events = components::TerminalEvents(!o.json, !o.json || o.progress);
  std::unique_ptr<scope::LiveScope> live;
  if (o.tune) {  // the tuning panel sends updates: only the configuration host's launcher may
    const runtime::HostSpec* here =
        o.args.host.empty() ? &p.spec.hosts.front() : p.spec.FindHost(o.args.host);
    runtime::RequireConfigurationHost(p.spec, here, "--tune", "tune from there");
  }
  if (!o.scope.empty()) {
    live = std::make_unique<scope::LiveScope>(
        p.spec, o.scope, o.tune,
        p.spec.Samples(p.options.duration_s > 0.0 ? p.options.duration_s : p.spec.duration_s));
    if (o.tune)
      std::cerr << "crest launch: scope at " << live->tuning_url()
                << " (tuning: the address carries this run's token; give it to no one else)"
                << std::endl;
    else
      std::cerr << "crest launch: scope at " << live->url() << " (reads only; --tune to tune)"
                << std::endl;
    events = live->Feed(std::move(events));
  }
  const runtime::LaunchSummary s =
      runtime::RunLaunch(std::move(p.spec), std::move(p.options), std::move(events));
  if (o.json) {
    std::cout << runtime::ToJson(s).dump(2) << "\n";
  } else {
    PrintSummary(s);
  }
  return s.ok() ? kOk : kFailure;
}

}  // namespace

void AddLaunchCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<LaunchCommandOptions>();
  components::LaunchArgs& a = o->args;
  CLI::App* cmd =
      app.add_subcommand("launch", "Start and supervise this host's processes of a deployment");
  cmd->add_option("deploy", a.deploy, "deploy file")->required();
  cmd->add_option("--host", a.host, "which host of the deploy file this is");
  cmd->add_option("--bus", a.bus,
                  "bus for every process (fastdds, cyclonedds) or per process: name=bus,...");
  cmd->add_option("--params", a.params, "another parameter file per component: kind=file,...");
  cmd->add_option("--rate-hz", a.rate_hz,
                  "run at this sample rate instead of the deploy file's (certified, and the "
                  "controller discretised, at it)");
  cmd->add_option("--security", a.security,
                  "DDS-Security for every participant with the files of this folder (crest "
                  "security init; the deploy file's security.protection, else encrypt)");
  cmd->add_flag("--progress", o->progress,
                "progress and identified lines on stderr, also with --json");
  cmd->add_option("--duration-s", a.duration_s, "run length (default: the deploy file's)")
      ->check(Positive(kMaxRunS));
  cmd->add_flag("--force", a.force, "overwrite an existing record and an earlier run in --run-dir");
  cmd->add_option("--record", a.record,
                  "write the loop signals (k, r, y, n, e, u, reset) to this CSV");
  cmd->add_option("--domain", a.domain, "DDS domain id (overrides the deploy file)")
      ->check(Within(0, kMaxDomainId));
  cmd->add_option(
      "--update", a.update,
      "a live update applied at sample K: K:p=..,gamma=.., K:r=METRES or K:reference={YAML map}");
  cmd->add_flag("--allow-uncertified", a.allow_uncertified,
                "run uncertified controllers and updates (logged)");
  cmd->add_option("--run-dir", a.run_dir, "folder for files the components write");
  cmd->add_option("--run-id", a.run_id,
                  "the run's secret id, 16 to 64 of [A-Za-z0-9_-] (crest run-id makes one): the "
                  "same on every host of a multi-host deployment, which needs it; default on one "
                  "host: a fresh one. Prefer the environment (ps shows a command line)")
      ->envname(runtime::kRunIdVariable);
  cmd->add_option("--timeout-s", a.timeout_s, "give up after this long without progress")
      ->check(Positive(kMaxRunS));
  cmd->add_flag("--json", o->json, "print a JSON summary");
  cmd->add_option("--scope", o->scope,
                  "serve the live scope at 127.0.0.1:PORT for the length of the run (0: any "
                  "free port; the address is printed)");
  cmd->add_flag("--tune", o->tune,
                "with --scope: the tuning panel, for whoever has the printed address (it carries "
                "a token made for this run)");
  cmd->callback(
      [o, exit_code] { *exit_code = Guard("launch", [&] { return RunLaunchCommand(*o); }); });
}

void AddRunIdCommand(CLI::App& app, int* exit_code) {
  CLI::App* cmd = app.add_subcommand(
      "run-id",
      "Print a fresh run id (128 random bits) for the hosts of a multi-host run to share: "
      "export CREST_RUN_ID=$(crest run-id) on each host's crest launch");
  cmd->callback([exit_code] {
    std::cout << runtime::NewRunId() << "\n";
    *exit_code = kOk;
  });
}

}  // namespace crest::cli
