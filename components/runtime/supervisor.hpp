#pragma once
// Child processes of a launcher: start (fork and exec, no shell), poll without blocking, stop
// (SIGTERM, then SIGKILL after a grace period) and describe how each ended. Used by
// runtime::Launcher for a deployment's processes and by the commands that run a child crest.
//
// Every call is made on one thread (the launcher's); nothing here installs signal handlers.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace crest::runtime {

// The path of the running executable (/proc/self/exe): a launcher starts its processes from the
// executable it runs in, so an installed crest runs installed processes.
std::filesystem::path SelfExecutable();

// "exit status 1", "killed by signal 9 (Killed)".
std::string DescribeExit(int wait_status);

// True for a wait status of a normal exit with code 0.
bool ExitedCleanly(int wait_status);

class ProcessSupervisor {
 public:
  struct Child {
    std::string name;
    pid_t pid = -1;
    bool exited = false;
    int status = 0;      // the wait status, once exited
    double cpu_s = 0.0;  // its user + system CPU time, once exited (getrusage of the child)
  };

  ProcessSupervisor() = default;
  ProcessSupervisor(const ProcessSupervisor&) = delete;
  ProcessSupervisor& operator=(const ProcessSupervisor&) = delete;
  // Stops (and reaps) every child still running.
  ~ProcessSupervisor();

  // Starts argv[0] with argv (stdout and stderr inherited, or stderr appended to stderr_file) and
  // this process's environment with each "NAME=VALUE" of environment set ("NAME" alone: removed).
  // Throws std::runtime_error when fork fails; an executable that cannot be run exits 127. The
  // child gets SIGHUP when the thread that started it ends, however it ends (PR_SET_PDEATHSIG):
  // no process of a deployment outlives a launcher killed with -9.
  void Start(const std::string& name, const std::vector<std::string>& argv,
             const std::optional<std::filesystem::path>& stderr_file = std::nullopt,
             const std::vector<std::string>& environment = {});
  // Reaps every child that has ended since the last call, without blocking; returns their indices.
  std::vector<size_t> Poll();
  // SIGTERM to every child still running (and SIGCONT, so that a stopped one handles it), then
  // waits up to grace for them to end, then SIGKILL to the rest (and waits for those). Returns the
  // names of the children that had to be killed.
  std::vector<std::string> StopAll(std::chrono::milliseconds grace);
  // Sends signal to one child still running (tests, and kill on request).
  void Signal(size_t index, int signal);

  const std::vector<Child>& children() const { return children_; }
  // The CPU time (user + system) the children still running have used so far, summed: their
  // process CPU clocks (clock_getcpuclockid), to the nanosecond.
  double RunningCpuS() const;
  // The CPU time and the times scheduled in of every thread of the children still running, one
  // entry per process and thread name (threads of one name summed): where a loop's CPU goes.
  // From /proc/<pid>/task/*/schedstat (ns; a thread that has ended since is not counted).
  struct ThreadCpu {
    std::string process;  // the child's name
    std::string thread;   // its name (comm); "main": the process's first thread; "unnamed": the
                          // threads that carry the process's name (never named themselves)
    int threads = 0;      // how many of that name
    double cpu_s = 0.0;
    uint64_t switches = 0;
  };
  std::vector<ThreadCpu> RunningThreadCpu() const;
  // The children still running that the kernel holds stopped (SIGSTOP, a debugger: state T or t
  // in /proc/<pid>/stat), by name: a stopped reader stalls a lockstep loop without a word.
  std::vector<std::string> Stopped() const;
  bool AllExited() const;

 private:
  std::vector<Child> children_;
};

// Runs argv (no shell) to the end, stdout captured into *out, stderr into *err when given (else
// discarded); on_stderr, when given, sees stderr as it arrives. Returns the exit code, or 128 +
// signal. Throws std::runtime_error when the process cannot be started.
int RunCapture(const std::vector<std::string>& argv, std::string* out, std::string* err = nullptr,
               const std::function<void(const std::string&)>& on_stderr = {});

}  // namespace crest::runtime
