#pragma once
// Runs a shell command for CLI and multi-process tests.

#include <string>

namespace crest::test {

struct CommandResult {
  int exit_code;    // -1 when killed by a signal
  std::string out;  // stdout and stderr together
};

CommandResult RunCommand(const std::string& command);

// The crest executable under test with arguments.
CommandResult Crest(const std::string& args);

// A fresh empty folder under the temporary directory, unique to this process and name.
std::string TempDir(const std::string& name);

}  // namespace crest::test
