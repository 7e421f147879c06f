#pragma once
// Runs a shell command for CLI and multi-process tests.

#include <cstdlib>
#include <optional>
#include <string>
#include <utility>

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
// "user@host" of whoever runs the tests: how crest launch names its operator in each update.
std::string ThisUserAtHost();

// An environment variable set while it lives (the commands a test runs inherit it), then as before.
class ScopedEnv {
 public:
  ScopedEnv(std::string name, const std::string& value) : name_(std::move(name)) {
    if (const char* v = std::getenv(name_.c_str())) before_ = v;
    setenv(name_.c_str(), value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (before_)
      setenv(name_.c_str(), before_->c_str(), 1);
    else
      unsetenv(name_.c_str());
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  std::string name_;
  std::optional<std::string> before_;
};

}  // namespace crest::test
