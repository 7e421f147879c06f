#include "support/run_command.hpp"

#include <gtest/gtest.h>
#include <pwd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <vector>

namespace crest::test {

namespace {

CommandResult Run(const std::string& full) {
  FILE* pipe = popen(full.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), pipe)) out.append(buf.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, ""};
}

}  // namespace

CommandResult RunCommand(const std::string& command) { return Run(command + " 2>&1"); }

CommandResult RunCommandSplit(const std::string& command) {
  static int calls = 0;
  const std::filesystem::path err_file =
      std::filesystem::temp_directory_path() /
      ("crest-stderr-" + std::to_string(::getpid()) + "-" + std::to_string(++calls));
  CommandResult r = Run(command + " 2>" + err_file.string());
  std::ifstream in(err_file);
  r.err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  std::filesystem::remove(err_file);
  return r;
}

CommandResult Crest(const std::string& args) {
  return RunCommand(std::string(CREST_EXECUTABLE) + " " + args);
}

CommandResult CrestSplit(const std::string& args) {
  return RunCommandSplit(std::string(CREST_EXECUTABLE) + " " + args);
}

namespace {

// The folders TempDir made, removed when the test program ends with every test passed (a failed
// test's are kept to be looked at; its output names them).
struct Made {
  std::mutex mutex;
  std::vector<std::filesystem::path> dirs;
  ~Made() {
    const ::testing::UnitTest* u = ::testing::UnitTest::GetInstance();
    if (u->failed_test_count() > 0) return;
    std::error_code ec;
    for (const auto& d : dirs) std::filesystem::remove_all(d, ec);
  }
};
Made& made() {
  static Made m;
  return m;
}

}  // namespace

std::string TempDir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("crest-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::lock_guard<std::mutex> lock(made().mutex);
  made().dirs.push_back(dir);
  return dir.string();
}

}  // namespace crest::test

namespace crest::test {

std::string ThisUserAtHost() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  const passwd* pw = getpwuid(getuid());
  return std::string(pw ? pw->pw_name : "?") + "@" + host;
}

}  // namespace crest::test
