#pragma once
// Shared pieces of the crest command line: exit codes and the error guard every command runs in.

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/limits.hpp"

namespace crest::cli {

// Exit codes of every crest command.
enum ExitCode : int {
  kOk = 0,
  kFailure = 1,      // a run or computation failed (numerical failure, a component died, ...)
  kBadInput = 2,     // a file, key or argument cannot be used; nothing was started or written
  kNotCertified = 3  // the controller has no stability certificate, or measured data fail their
                     // quality checks (crest identify: too few good lines for plant.csv)
};

// Runs a command body; maps InvalidSpec to kBadInput, NotCertified to kNotCertified and other
// exceptions to kFailure, printing "crest <command>: <message>" to stderr.
int Guard(const std::string& command, const std::function<int()>& body);

// Each command adds its subcommand to app and stores its exit code in *exit_code when it runs.
void AddDesignCommand(CLI::App& app, int* exit_code);
void AddDfCommand(CLI::App& app, int* exit_code);
void AddBodeCommand(CLI::App& app, int* exit_code);
void AddStabilityCommand(CLI::App& app, int* exit_code);
void AddBenchCommand(CLI::App& app, int* exit_code);
void AddBenchLockstepCommand(CLI::App& bench, int* exit_code);  // under crest bench
void AddBenchRealtimeCommand(CLI::App& bench, int* exit_code);  // under crest bench
void AddProcessCommand(CLI::App& app, int* exit_code);
void AddLaunchCommand(CLI::App& app, int* exit_code);
void AddRunIdCommand(CLI::App& app, int* exit_code);  // in launch_command.cpp
void AddSimulateCommand(CLI::App& app, int* exit_code);
void AddReportCommand(CLI::App& app, int* exit_code);
void AddIdentifyCommand(CLI::App& app, int* exit_code);
void AddExperimentCommand(CLI::App& app, int* exit_code);
void AddMonitorCommand(CLI::App& app, int* exit_code);
void AddSecurityCommand(CLI::App& app, int* exit_code);
void AddScopeCommand(CLI::App& app, int* exit_code);

// Ranges of numeric options, checked on every value given (each element of a list): a value out
// of range, non-finite or not a number is a usage error (exit 2) naming the option and the value.
// Within: [lo, hi]; Positive: (0, hi].
CLI::Validator Within(double lo, double hi);
CLI::Validator Positive(double hi);

inline constexpr int kMaxHarmonic = 1001;  // crest df --harmonics (the others: common/limits.hpp)

// The 1, 5 and 15 minute load averages, as /proc/loadavg has them: printed beside every benchmark
// figure (the host's other load moves them all).
std::string LoadAverage();

// A figure for --json: the number, or null when there is none (NaN, infinite): never a made-up one.
inline nlohmann::json FiniteOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

// Frequencies from "--eval-hz 1,10,100": positive and finite, or InvalidSpec naming the option.
void CheckFrequencies(const std::vector<double>& hz, const std::string& option);

}  // namespace crest::cli
