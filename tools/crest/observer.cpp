#include "crest/observer.hpp"

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "crest/cli.hpp"
#include "runtime/status_seal.hpp"

namespace crest::cli {

void AddObserverOptions(CLI::App* cmd, ObserverArgs& a) {
  cmd->add_option("deploy", a.deploy, "deploy file of the running deployment")->required();
  cmd->add_option("--host", a.host, "which host of the deploy file this is (its network settings)");
  cmd->add_option("--bus", a.bus, "bus to listen on (default: the deployment's first DDS bus)");
  cmd->add_option("--domain", a.domain, "DDS domain id (overrides the deploy file)")
      ->check(Within(0, kMaxDomainId));
  cmd->add_option("--run-id", a.run_id,
                  "the run's secret id (as given to crest launch; CREST_RUN_ID): without it "
                  "nothing of a run is heard")
      ->envname(runtime::kRunIdVariable);
  cmd->add_option("--security", a.security,
                  "join a secured deployment with this folder's operator identity");
}

Observer JoinRun(const ObserverArgs& a, const std::string& participant_name) {
  Observer o{runtime::LoadDeploy(a.deploy, components::CrestCatalog()), nullptr};
  runtime::DeploySpec& spec = o.spec;
  runtime::OverrideBuses(spec, a.bus);
  runtime::OverrideSecurity(spec, a.security);
  if (a.domain >= 0) spec.domain_id = a.domain;
  if (!a.run_id.empty())
    runtime::CheckRunId(a.run_id, "--run-id (or " + std::string(runtime::kRunIdVariable) + ")");
  spec.run_id = a.run_id;
  const runtime::HostSpec* host = a.host.empty() ? &spec.hosts.front() : spec.FindHost(a.host);
  if (!host) throw InvalidSpec("--host " + a.host + ": no such host in " + a.deploy);
  std::string bus_name;
  for (const auto& h : spec.hosts)
    for (const auto& p : h.processes)
      if (bus_name.empty() && p.bus != "memory") bus_name = p.bus;
  if (bus_name.empty())
    throw InvalidSpec(a.deploy +
                      ": every process uses the memory bus; there is nothing to listen to");
  transport::BusOptions options =
      runtime::BusOptionsFor(spec, *host, participant_name, security::kOperator);
  options.backend = bus_name;
  o.bus = transport::Bus::Create(options);
  return o;
}

}  // namespace crest::cli
