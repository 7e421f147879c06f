#pragma once
// One process of a deployment: creates its buses and components, waits for its peers, runs, stops
// cleanly on SIGINT/SIGTERM (actuator to its safe value, DDS entities deleted so no shared-memory
// files are left), and publishes every component's status at 10 Hz.
//
// Peers on other hosts are watched by their statuses (10 Hz, sealed: runtime/status_seal.hpp): once
// the run has started, a process of another host that has not finished and is silent for
// kPeerLease fails every running component here, naming the host and its components ("host
// analysis lost: ..."), so that a cut link or a dead host ends the run on every host within the
// lease, the stage at its safe value, in lockstep too (issue 37, item 1). Processes of this host
// are the launcher's to watch (it sees them end at once).
//
// Exit codes: 0 finished or stopped on request, 1 a component failed (its Step returned
// StepStatus::kFailed, or Configure threw something other than InvalidSpec) or its peers never
// came, 2 bad configuration (nothing was started). A failed component stops the whole process:
// every trigger is unbound, every component's SafeStop runs (the actuator drives its safe value),
// the last status says kFailed with the component's last_error, and the process exits 1.

#include <chrono>
#include <filesystem>
#include <string>

#include "runtime/component.hpp"

namespace crest::runtime {

// Ten status periods: a host whose processes are silent this long is lost.
inline constexpr std::chrono::milliseconds kPeerLease{1000};
// How long a process waits, at most, for a peer that runs another deployment to say which of its
// entries differ (one comes with each status: runtime/deployment_digest.hpp) before it refuses to
// start without naming them.
inline constexpr std::chrono::milliseconds kDigestWait{3000};

struct ProcessOptions {
  std::filesystem::path deploy;
  std::string process;             // which process of the deploy file
  int domain = -1;                 // override the deploy file's domain id
  std::string bus;                 // --bus override (see OverrideBuses)
  std::string params;              // --params override (see OverrideParams)
  double rate_hz = 0.0;            // --rate-hz override (see OverrideRate)
  std::string run_id;              // the run's id (see DeploySpec::run_id)
  std::filesystem::path security;  // --security override (see OverrideSecurity)
  double duration_s = 0.0;         // 0: the deploy file's
  bool allow_uncertified = false;
  bool expect_config = false;
  bool with_launcher = false;
  bool exit_when_finished = false;  // otherwise wait for SIGTERM once finished (the launcher's way)
  std::filesystem::path run_dir = ".";
  double ready_timeout_s = 60.0;
};

// catalog: the kinds the deploy file may name; factory: makes each component of this process.
int RunProcess(const ProcessOptions& options, const Catalog& catalog,
               const ComponentFactory& factory);

// Where a process that could not be configured leaves why ("enc.yaml:4: unknown key
// driver.options.mass_kgg"): run_dir/<process>.error, read by the launcher for its summary.
inline std::filesystem::path ProcessFailureFile(const std::filesystem::path& run_dir,
                                                const std::string& process) {
  return run_dir / (process + ".error");
}

// Installs SIGINT and SIGTERM handlers that request a clean stop.
void InstallStopHandlers();
bool StopRequested();

}  // namespace crest::runtime
