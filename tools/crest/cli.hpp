#pragma once
// Shared pieces of the crest command line: exit codes and the error guard every command runs in.

#include <sys/types.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace crest::cli {

// Exit codes of every crest command.
enum ExitCode : int {
  kOk = 0,
  kFailure = 1,     // a run or computation failed (numerical failure, a component died, ...)
  kBadInput = 2,    // a file, key or argument cannot be used; nothing was started or written
  kNotCertified = 3 // the controller has no stability certificate
};

// Runs a command body; maps InvalidSpec to kBadInput and other exceptions to kFailure, printing
// "crest <command>: <message>" to stderr.
int Guard(const std::string& command, const std::function<int()>& body);

// Each command adds its subcommand to app and stores its exit code in *exit_code when it runs.
void AddDesignCommand(CLI::App& app, int* exit_code);
void AddDfCommand(CLI::App& app, int* exit_code);
void AddBodeCommand(CLI::App& app, int* exit_code);
void AddStabilityCommand(CLI::App& app, int* exit_code);
void AddBenchCommand(CLI::App& app, int* exit_code);
void AddBenchLockstepCommand(CLI::App& bench, int* exit_code);  // under crest bench
void AddProcessCommand(CLI::App& app, int* exit_code);
void AddLaunchCommand(CLI::App& app, int* exit_code);
void AddSimulateCommand(CLI::App& app, int* exit_code);
void AddReportCommand(CLI::App& app, int* exit_code);
void AddIdentifyCommand(CLI::App& app, int* exit_code);
void AddExperimentCommand(CLI::App& app, int* exit_code);
void AddMonitorCommand(CLI::App& app, int* exit_code);

// Starts this crest executable with args (no shell, stdout and stderr inherited); returns its pid
// without waiting (127 is its exit status when it could not be executed).
pid_t SpawnSelf(const std::vector<std::string>& args);

// Runs this crest executable with args (no shell), stdout captured into *out, stderr into
// *err when given (else discarded). Returns the exit status (or 128 + signal).
// on_stderr, when given, sees stderr as it arrives (for passing progress through).
int RunSelf(const std::vector<std::string>& args, std::string* out, std::string* err = nullptr,
            const std::function<void(const std::string&)>& on_stderr = {});

// One lockstep run of a deployment through crest launch in a child process, for the commands that
// run studies on it (crest identify, crest experiment): params overrides kind=file,..., the loop
// signals recorded to record. The launcher's stderr goes to run_dir/launch.log and its JSON summary
// to run_dir/launch.json. Returns the summary; throws std::runtime_error naming the log when the run
// failed. progress: pass the launcher's progress lines through to this terminal.
struct LaunchRequest {
  std::string deploy;
  std::string params;
  double duration_s = 0.0;
  std::filesystem::path run_dir;
  std::filesystem::path record;
  std::string bus;
  int domain = -1;
  bool allow_uncertified = false;
  bool progress = false;
};
nlohmann::json LaunchAndWait(const LaunchRequest& request);

// Frequencies from "--eval-hz 1,10,100": positive and finite, or InvalidSpec naming the option.
void CheckFrequencies(const std::vector<double>& hz, const std::string& option);

}  // namespace crest::cli
