#pragma once
// Joining a running deployment from outside it (crest monitor, crest scope): the deploy file with
// --bus, --security and --domain applied, the run's id, and a participant on its bus (the
// operator's identity when it is secured).
#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "runtime/deploy.hpp"
#include "transport/bus.hpp"

namespace crest::cli {

struct ObserverArgs {
  std::string deploy;
  std::string host;
  std::string bus;
  int domain = -1;
  std::string run_id;
  std::string security;  // --security DIR: join a secured deployment as the operator
};

// The deploy argument and --host, --bus, --domain, --run-id, --security.
void AddObserverOptions(CLI::App* cmd, ObserverArgs& a);

struct Observer {
  runtime::DeploySpec spec;
  std::unique_ptr<transport::Bus> bus;
};

// Throws InvalidSpec for an unknown host or a deployment with no DDS bus to listen to.
Observer JoinRun(const ObserverArgs& a, const std::string& participant_name);

}  // namespace crest::cli
