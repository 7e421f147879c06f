#include "registry/launch.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "actuator_output/actuator_params.hpp"
#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "io/strict_yaml.hpp"
#include "registry/registry.hpp"
#include "reset_controller/controller_params.hpp"
#include "runtime/host_check.hpp"
#include "runtime/priority.hpp"
#include "runtime/status_seal.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::components {

namespace {

// The run's secret id (runtime/status_seal.hpp): --run-id or CREST_RUN_ID as given (checked), or
// a fresh one for a deployment on one host (its launcher starts every process and hands it on).
// The hosts of a multi-host deployment must be given the same one: none is refused, since an id
// every host could work out alone (from the layout, as before) is one an attacker can work out too
// (issue 35, finding 3).
std::string RunIdFor(const LaunchArgs& a, const runtime::DeploySpec& spec) {
  if (!a.run_id.empty()) {
    runtime::CheckRunId(a.run_id, "--run-id (or " + std::string(runtime::kRunIdVariable) + ")");
    return a.run_id;
  }
  if (spec.hosts.size() != 1)
    throw InvalidSpec(a.deploy.string() + ": a deployment on " + std::to_string(spec.hosts.size()) +
                      " hosts needs the same run id on every host, a secret: export " +
                      runtime::kRunIdVariable + "=$(crest run-id) and give it to each host's " +
                      "crest launch (or --run-id)");
  return runtime::NewRunId();
}

// A secured deployment's files for what this host starts (its processes and the operator, which
// crest launch joins as), checked before anything starts: the vendors refuse a bad file only with
// "could not create participant", and a process would fail after its peers had started.
// The CA's key in the folder is refused (any process could sign itself permissions with it);
// what expires within 30 days is returned as warnings.
std::vector<std::string> CheckIdentitiesOfThisHost(const runtime::DeploySpec& spec,
                                                   const std::string& host) {
  if (!spec.security) return {};
  std::vector<std::string> identities{security::kOperator};
  for (const runtime::HostSpec& h : spec.hosts)
    if (host.empty() ? spec.hosts.size() == 1 : h.name == host)
      for (const runtime::ProcessSpec& p : h.processes) identities.push_back(p.name);
  security::RefuseCaKeyIn(spec.security->dir);
  for (const std::string& identity : identities)
    security::CheckIdentity(
        security::FilesOf(spec.security->dir, identity, spec.security->protection), identity,
        spec.domain_id);
  return security::ExpiryWarnings(spec.security->dir, identities, spec.security->protection);
}

}  // namespace

PreparedLaunch PrepareLaunch(const LaunchArgs& a) {
  PreparedLaunch p{runtime::LoadDeploy(a.deploy, CrestCatalog()), {}};
  runtime::DeploySpec& spec = p.spec;
  runtime::OverrideBuses(spec, a.bus);
  runtime::OverrideParams(spec, a.params);
  runtime::OverrideRate(spec, a.rate_hz);
  runtime::OverrideSecurity(spec, a.security);
  if (a.domain >= 0) spec.domain_id = a.domain;
  spec.run_id = RunIdFor(a, spec);
  runtime::CheckSecurable(spec);
  runtime::LaunchOptions& o = p.options;
  o.warnings = CheckIdentitiesOfThisHost(spec, a.host);
  const DeploymentCheck check = CheckDeployment(spec, a.allow_uncertified);
  o.uncertified = check.uncertified;
  o.certificate = check.certificate;
  o.deploy = a.deploy;
  o.host = a.host;
  o.bus = a.bus;
  o.params = a.params;
  o.rate_hz = a.rate_hz;
  o.security = a.security.empty() ? std::filesystem::path() : spec.security->dir;
  o.duration_s = a.duration_s;
  o.record = a.record;
  o.allow_uncertified = a.allow_uncertified;
  o.run_dir = a.run_dir;
  o.force = a.force;
  // Nothing earlier is overwritten without --force, and this is found before anything starts.
  if (!a.force && !a.record.empty() && std::filesystem::exists(a.record)) {
    throw InvalidSpec("--record " + a.record.string() +
                      ": a record is already there; it is kept (--force overwrites it)");
  }
  if (!a.force && std::filesystem::exists(a.run_dir / "launch.json")) {
    throw InvalidSpec("--run-dir " + a.run_dir.string() +
                      " holds an earlier run (launch.json); it is kept (--force overwrites it)");
  }
  o.timeout_s = a.timeout_s;
  o.run_id_given = !a.run_id.empty();
  if (!a.update.empty()) {
    if (!spec.params.count("reset_controller"))
      throw InvalidSpec("--update: the deployment has no reset_controller");
    const ControllerParams cp = LoadControllerParams(
        spec.params.at("reset_controller"), spec.sample_rate_hz, spec.latency_budget_samples);
    const studies::LiveUpdate update = studies::ParseLiveUpdate(a.update, cp, spec.sample_rate_hz);
    // A reference the stage would follow saturated is refused before anything starts (the
    // controller would refuse it at the run's sample; crest simulate does).
    if (update.kind == messages::ConfigKind::kReference)
      CheckReferenceDrive(
          ReferenceFromText(update.reference, "--update", spec.sample_rate_hz, cp.travel_m),
          cp.controller, DriveLimitOf(spec.params), "--update");
    o.config = studies::ConfigOf(update, 1);
  }
  if (spec.mode == transport::Mode::kRealtime) {
    int watchdog_periods = 0;
    if (spec.params.count("actuator_output")) {
      const ActuatorParams actuator = LoadActuatorParams(spec.params.at("actuator_output"));
      watchdog_periods = actuator.watchdog_periods;
      o.failure_grace =
          std::chrono::duration<double>(2.0 * watchdog_periods / spec.sample_rate_hz + 0.1);
    }
    // The loop's threads as the deployment asks, where this host lets them (each process falls
    // back the same way and says so in its log).
    const runtime::ThreadScheduling loop = runtime::LoopScheduling(spec);
    if (const std::string refused = runtime::SchedulingRefusedHere(loop); !refused.empty())
      o.warnings.push_back("realtime: " + refused +
                           ": the loop runs at normal priority (deploy/README.md, \"Realtime\", "
                           "says how to permit it)");
    for (std::string& w :
         runtime::TimingWarnings(spec.name, spec.sample_rate_hz, spec.deadline_periods,
                                 watchdog_periods, spec.latency_budget_samples))
      o.warnings.push_back(std::move(w));
  }
  return p;
}

runtime::LaunchEvents TerminalEvents(bool lines, bool progress) {
  runtime::LaunchEvents e;
  if (lines || progress) {
    e.response = [](const messages::FrequencyResponse& fr) {
      std::cerr << "crest launch: line " << fr.index << " at " << fr.frequency_hz << " Hz: |T| "
                << 20.0 * std::log10(std::hypot(fr.t_re, fr.t_im)) << " dB, coherence "
                << fr.coherence << "\n";
    };
    e.progress = [](uint64_t next_k, uint64_t samples, double left) {
      std::cerr << "crest launch: " << next_k << " / " << samples << " samples, "
                << static_cast<int>(100.0 * static_cast<double>(next_k) /
                                    static_cast<double>(samples))
                << " %"
                << (next_k > 0
                        ? ", about " + std::to_string(static_cast<int>(std::ceil(left))) + " s left"
                        : std::string())
                << "   \r" << std::flush;
    };
  }
  if (lines) {
    e.answer = [](const messages::ConfigStatus& a) {
      std::cerr << "crest launch: configuration " << a.config_id
                << (a.state == messages::ConfigState::kAccepted
                        ? " applied at sample " + std::to_string(a.applied_at_k)
                        : " refused: " + messages::Text(a.reason))
                << "\n";
    };
    e.failure = [](const std::string& failure) {
      std::cerr << "\ncrest launch: " << failure << "\n";
    };
  }
  return e;
}

nlohmann::json LaunchAndWait(const LaunchArgs& args, bool progress) {
  PreparedLaunch p = PrepareLaunch(args);
  const std::filesystem::path log = args.run_dir / "launch.log";
  io::WriteFileAtomically(log, "");
  p.options.process_log = log;
  const runtime::LaunchSummary s =
      runtime::RunLaunch(std::move(p.spec), std::move(p.options), TerminalEvents(false, progress));
  if (progress) std::cerr << "\n";
  const nlohmann::json summary = runtime::ToJson(s);  // RunLaunch wrote it to launch.json
  if (!s.ok()) {
    throw std::runtime_error("the distributed run of " + args.deploy.string() +
                             " failed: " + s.failure + " (log: " + log.string() + ")");
  }
  return summary;
}

}  // namespace crest::components
