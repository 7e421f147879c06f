#include "runtime/supervisor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <thread>

namespace crest::runtime {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<char*> Argv(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  return argv;
}

}  // namespace

std::filesystem::path SelfExecutable() {
  char path[4096];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof(path) - 1);
  if (n <= 0) throw std::runtime_error("cannot find the running executable (/proc/self/exe)");
  return std::string(path, static_cast<size_t>(n));
}

std::string DescribeExit(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return "killed by signal " + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  }
  return "status " + std::to_string(status);
}

bool ExitedCleanly(int status) { return WIFEXITED(status) && WEXITSTATUS(status) == 0; }

ProcessSupervisor::~ProcessSupervisor() { StopAll(std::chrono::milliseconds(2000)); }

void ProcessSupervisor::Start(const std::string& name, const std::vector<std::string>& args,
                              const std::optional<std::filesystem::path>& stderr_file,
                              const std::vector<std::string>& environment) {
  if (args.empty()) throw std::runtime_error("process " + name + ": no command");
  std::vector<char*> argv = Argv(args);  // built before fork: no allocation in the child
  // This process's environment, each variable environment names replaced (or removed: NAME alone).
  std::vector<std::string> env;
  const auto named = [&environment](const std::string& entry) {
    const std::string variable = entry.substr(0, entry.find('='));
    return std::any_of(environment.begin(), environment.end(),
                       [&](const std::string& e) { return e.substr(0, e.find('=')) == variable; });
  };
  for (char** e = environ; *e; ++e)
    if (!named(*e)) env.emplace_back(*e);
  for (const std::string& e : environment)
    if (e.find('=') != std::string::npos) env.push_back(e);
  std::vector<char*> envp = Argv(env);
  const int log_fd =
      stderr_file ? open(stderr_file->c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644)
                  : -1;
  if (stderr_file && log_fd < 0) {
    throw std::runtime_error("process " + name + ": cannot open " + stderr_file->string() + ": " +
                             std::strerror(errno));
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    if (log_fd >= 0) close(log_fd);
    throw std::runtime_error("process " + name + ": fork failed: " + std::strerror(errno));
  }
  if (pid == 0) {
    // The child dies with its supervisor, however that ends (kill -9 included): SIGHUP, which a
    // crest process takes as a clean stop (the actuator to its safe value) that fails what still
    // ran (its launcher is gone: runtime/host.cpp). Also when the supervisor died before this line.
    prctl(PR_SET_PDEATHSIG, SIGHUP);
    if (getppid() != parent) _exit(125);
    if (log_fd >= 0) dup2(log_fd, 2);
    // Nothing of the supervisor's but stdin, stdout and stderr: its DDS sockets (the middleware
    // does not mark them close-on-exec) stayed open in every process it started.
    close_range(3, ~0U, 0);
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  if (log_fd >= 0) close(log_fd);
  children_.push_back({name, pid, false, 0});
}

namespace {

double CpuSeconds(const rusage& u) {
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace

std::vector<size_t> ProcessSupervisor::Poll() {
  std::vector<size_t> ended;
  for (size_t i = 0; i < children_.size(); ++i) {
    Child& c = children_[i];
    if (c.exited) continue;
    int status = 0;
    rusage usage{};
    if (wait4(c.pid, &status, WNOHANG, &usage) == c.pid) {
      c.exited = true;
      c.status = status;
      c.cpu_s = CpuSeconds(usage);
      ended.push_back(i);
    }
  }
  return ended;
}

std::vector<std::string> ProcessSupervisor::StopAll(std::chrono::milliseconds grace) {
  for (const Child& c : children_) {
    if (c.exited) continue;
    kill(c.pid, SIGTERM);
    kill(c.pid, SIGCONT);  // a stopped child (SIGSTOP) handles its SIGTERM too: a clean stop
  }
  const auto deadline = Clock::now() + grace;
  while (!AllExited() && Clock::now() < deadline) {
    Poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::vector<std::string> killed;
  for (Child& c : children_) {
    if (c.exited) continue;
    kill(c.pid, SIGKILL);
    killed.push_back(c.name);
    int status = 0;
    rusage usage{};
    while (wait4(c.pid, &status, 0, &usage) < 0 && errno == EINTR) {
    }
    c.exited = true;
    c.status = status;
    c.cpu_s = CpuSeconds(usage);
  }
  return killed;
}

void ProcessSupervisor::Signal(size_t index, int signal) {
  if (index < children_.size() && !children_[index].exited) kill(children_[index].pid, signal);
}

double ProcessSupervisor::RunningCpuS() const {
  double sum = 0.0;
  for (const Child& c : children_) {
    clockid_t clock{};
    timespec t{};
    if (c.exited || clock_getcpuclockid(c.pid, &clock) != 0 || clock_gettime(clock, &t) != 0)
      continue;
    sum += static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) / 1e9;
  }
  return sum;
}

std::vector<std::string> ProcessSupervisor::Stopped() const {
  std::vector<std::string> stopped;
  for (const Child& c : children_) {
    if (c.exited) continue;
    std::ifstream stat("/proc/" + std::to_string(c.pid) + "/stat");
    std::string line;
    std::getline(stat, line);
    // "pid (comm) S ...": the state follows the last ')' (a comm may hold one).
    const size_t close = line.rfind(')');
    if (close != std::string::npos && close + 2 < line.size() &&
        (line[close + 2] == 'T' || line[close + 2] == 't'))
      stopped.push_back(c.name);
  }
  return stopped;
}

std::vector<ProcessSupervisor::ThreadCpu> ProcessSupervisor::RunningThreadCpu() const {
  std::vector<ThreadCpu> out;
  for (const Child& c : children_) {
    if (c.exited) continue;
    const std::filesystem::path tasks = "/proc/" + std::to_string(c.pid) + "/task";
    std::string process_comm;
    std::getline(std::ifstream("/proc/" + std::to_string(c.pid) + "/comm"), process_comm);
    std::error_code ec;
    for (const auto& task : std::filesystem::directory_iterator(tasks, ec)) {
      std::ifstream comm(task.path() / "comm"), sched(task.path() / "schedstat");
      std::string name;
      unsigned long long run_ns = 0, wait_ns = 0, slices = 0;
      if (!std::getline(comm, name) || !(sched >> run_ns >> wait_ns >> slices)) continue;
      // The first thread, and the threads that never named themselves (they carry its name).
      if (task.path().filename() == std::to_string(c.pid))
        name = "main";
      else if (name == process_comm)
        name = "unnamed";
      auto same = [&](const ThreadCpu& t) { return t.process == c.name && t.thread == name; };
      auto at = std::find_if(out.begin(), out.end(), same);
      if (at == out.end()) at = out.insert(out.end(), ThreadCpu{c.name, name});
      at->threads += 1;
      at->cpu_s += static_cast<double>(run_ns) / 1e9;
      at->switches += slices;
    }
  }
  return out;
}

bool ProcessSupervisor::AllExited() const {
  for (const Child& c : children_)
    if (!c.exited) return false;
  return true;
}

int RunCapture(const std::vector<std::string>& args, std::string* out, std::string* err,
               const std::function<void(const std::string&)>& on_stderr) {
  if (args.empty()) throw std::runtime_error("RunCapture: no command");
  std::vector<char*> argv = Argv(args);
  int out_pipe[2], err_pipe[2];
  if (pipe(out_pipe) != 0) throw std::runtime_error("pipe failed");
  if (pipe(err_pipe) != 0) {
    close(out_pipe[0]), close(out_pipe[1]);
    throw std::runtime_error("pipe failed");
  }
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    dup2(out_pipe[1], 1);
    dup2(err_pipe[1], 2);
    close(out_pipe[0]), close(out_pipe[1]), close(err_pipe[0]), close(err_pipe[1]);
    execv(argv[0], argv.data());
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

}  // namespace crest::runtime
