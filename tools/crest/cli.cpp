#include "crest/cli.hpp"

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "io/strict_yaml.hpp"

namespace crest::cli {

int Guard(const std::string& command, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InvalidSpec& e) {
    std::cerr << "crest " << command << ": " << e.what() << "\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "crest " << command << ": error: " << e.what() << "\n";
    return kFailure;
  }
}

pid_t SpawnSelf(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    static const std::string self = "/proc/self/exe";
    argv.push_back(const_cast<char*>(self.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(self.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

int RunSelf(const std::vector<std::string>& args, std::string* out, std::string* err,
            const std::function<void(const std::string&)>& on_stderr) {
  char path[4096];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof(path) - 1);
  if (n <= 0) throw std::runtime_error("cannot find the crest executable (/proc/self/exe)");
  const std::string self(path, static_cast<size_t>(n));
  int out_pipe[2], err_pipe[2];
  if (pipe(out_pipe) != 0 || pipe(err_pipe) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    dup2(out_pipe[1], 1);
    dup2(err_pipe[1], 2);
    close(out_pipe[0]), close(out_pipe[1]), close(err_pipe[0]), close(err_pipe[1]);
    std::vector<char*> argv{const_cast<char*>(self.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(self.c_str(), argv.data());
    _exit(127);
  }
  close(out_pipe[1]), close(err_pipe[1]);
  // Both pipes drained together, so that neither side blocks on a full one.
  std::string o, e;
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open_fds = 2;
  char buffer[4096];
  while (open_fds > 0) {
    if (poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (pollfd& f : fds) {
      if (f.fd < 0 || !(f.revents & (POLLIN | POLLHUP))) continue;
      const ssize_t got = read(f.fd, buffer, sizeof buffer);
      if (got <= 0) {
        close(f.fd);
        f.fd = -1;
        --open_fds;
      } else {
        (&f == &fds[0] ? o : e).append(buffer, static_cast<size_t>(got));
        if (&f == &fds[1] && on_stderr) on_stderr(std::string(buffer, static_cast<size_t>(got)));
      }
    }
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (out) *out = std::move(o);
  if (err) *err = std::move(e);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

void CheckFrequencies(const std::vector<double>& hz, const std::string& option) {
  for (double f : hz) {
    if (!std::isfinite(f) || f <= 0.0) {
      throw InvalidSpec(option + " = " + FormatNumber(f) + " must be a positive frequency in Hz");
    }
  }
}

nlohmann::json LaunchAndWait(const LaunchRequest& r) {
  std::ostringstream duration;
  duration << std::setprecision(17) << r.duration_s;
  std::vector<std::string> args{"launch", r.deploy, "--duration-s", duration.str(), "--run-dir", r.run_dir.string(),
                                "--record", r.record.string(), "--json"};
  if (!r.params.empty()) args.insert(args.end(), {"--params", r.params});
  if (!r.bus.empty()) args.insert(args.end(), {"--bus", r.bus});
  if (r.domain >= 0) args.insert(args.end(), {"--domain", std::to_string(r.domain)});
  if (r.allow_uncertified) args.push_back("--allow-uncertified");
  // Progress and each identified line as they come: the launcher's own lines, passed on.
  std::function<void(const std::string&)> progress;
  std::string pending;
  if (r.progress) {
    args.push_back("--progress");
    progress = [&pending](const std::string& chunk) {
      pending += chunk;
      for (size_t end; (end = pending.find_first_of("\r\n")) != std::string::npos;) {
        const std::string line = pending.substr(0, end + 1);
        pending.erase(0, end + 1);
        if (line.rfind("crest launch: ", 0) == 0) std::cerr << line << std::flush;
      }
    };
  }
  std::string stdout_text, stderr_text;
  const int status = RunSelf(args, &stdout_text, &stderr_text, progress);
  if (progress) std::cerr << "\n";
  io::WriteFileAtomically(r.run_dir / "launch.log", stderr_text);
  io::WriteFileAtomically(r.run_dir / "launch.json", stdout_text);
  nlohmann::json summary = nlohmann::json::parse(stdout_text, nullptr, false);
  if (status != 0 || !summary.is_object() || !summary.value("ok", false)) {
    throw std::runtime_error("the distributed run of " + r.deploy + " failed" +
                             (summary.is_object() && summary["failure"].is_string() ? ": " + summary["failure"].get<std::string>() : "") +
                             " (log: " + (r.run_dir / "launch.log").string() + ")");
  }
  return summary;
}

}  // namespace crest::cli
