#pragma once
// Runs a shell command for CLI and multi-process tests.

#include <string>

namespace crest::test {

struct CommandResult {
  int exit_code;    // -1 when killed by a signal
  std::string out;  // stdout and stderr together (RunCommand) or stdout alone (RunCommandSplit)
  std::string err;  // stderr (RunCommandSplit only)
};

CommandResult RunCommand(const std::string& command);
// stdout and stderr apart: for commands whose stdout is JSON while they log to stderr.
CommandResult RunCommandSplit(const std::string& command);

// The crest executable under test with arguments.
CommandResult Crest(const std::string& args);
CommandResult CrestSplit(const std::string& args);

// A fresh empty folder under the temporary directory, unique to this process and name; removed when
// the test program ends with no test failed.
std::string TempDir(const std::string& name);

}  // namespace crest::test
