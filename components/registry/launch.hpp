#pragma once
// What crest launch does around runtime::Launcher for crest's own components: the deployment
// loaded and checked as every process will check it, the launcher's options from the command
// line, what a terminal shows as the run goes, and one whole distributed run for the commands that
// run studies on a deployment (crest identify, crest experiment).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "runtime/launcher.hpp"

namespace crest::components {

// crest launch's command line.
struct LaunchArgs {
  std::filesystem::path deploy;
  std::string host;
  std::string bus;                 // --bus B or proc=B,...
  std::string params;              // --params kind=file,...
  double rate_hz = 0.0;            // --rate-hz (0: the deploy file's sample_rate_hz)
  std::filesystem::path security;  // --security DIR (see runtime::OverrideSecurity)
  double duration_s = 0.0;
  std::filesystem::path record;
  int domain = -1;
  std::string update;  // --update K:p=..,gamma=..
  bool allow_uncertified = false;
  std::filesystem::path run_dir = ".";
  bool force = false;  // overwrite an existing record, and an earlier run in run_dir
  double timeout_s = 60.0;
  // The run's id, the same on every host of a multi-host deployment; empty: a random one when the
  // deployment has one host, none otherwise (see DeploySpec::run_id).
  std::string run_id;
};

struct PreparedLaunch {
  runtime::DeploySpec spec;
  runtime::LaunchOptions options;
};

// Loads the deploy file with crest's catalog, applies --bus, --params and --domain, checks every
// parameter file with its component's loader and the controller's certificate (CheckDeployment),
// parses --update into the controller configuration to send, and sets the realtime failure grace
// from the actuator's watchdog (two watchdog periods and 100 ms). Throws InvalidSpec.
PreparedLaunch PrepareLaunch(const LaunchArgs& args);

// What crest launch prints on stderr as the run goes: each identified line and each configuration
// answer (lines), the progress line once a second (progress), a process that died (lines).
runtime::LaunchEvents TerminalEvents(bool lines, bool progress);

// One lockstep run of a deployment, in this process: the processes' stderr to run_dir/launch.log,
// the summary (crest launch --json's) to run_dir/launch.json. Returns the summary; throws
// std::runtime_error naming the log when the run failed. progress: the progress line and each
// identified line on stderr as they come.
nlohmann::json LaunchAndWait(const LaunchArgs& args, bool progress);

}  // namespace crest::components
