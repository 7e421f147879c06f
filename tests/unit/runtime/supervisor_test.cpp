// runtime::ProcessSupervisor against fake children (/bin/sh): one that exits with a code, one that
// hangs until stopped, one that dies by a signal, one that ignores SIGTERM and must be killed.
#include "runtime/supervisor.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <thread>

namespace crest::runtime {
namespace {

using namespace std::chrono_literals;

std::vector<std::string> Sh(const std::string& script) { return {"/bin/sh", "-c", script}; }

// Polls until every child has ended or timeout passes.
bool WaitAll(ProcessSupervisor& s, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!s.AllExited() && std::chrono::steady_clock::now() < until) {
    s.Poll();
    std::this_thread::sleep_for(5ms);
  }
  return s.AllExited();
}

TEST(Supervisor, AChildThatExitsIsReapedWithItsCode) {
  ProcessSupervisor s;
  s.Start("exits", Sh("exit 3"));
  ASSERT_TRUE(WaitAll(s, 5000ms));
  const auto& c = s.children().at(0);
  EXPECT_TRUE(WIFEXITED(c.status));
  EXPECT_EQ(WEXITSTATUS(c.status), 3);
  EXPECT_EQ(DescribeExit(c.status), "exit status 3");
  EXPECT_FALSE(ExitedCleanly(c.status));
  EXPECT_TRUE(s.Poll().empty());  // reported once
}

TEST(Supervisor, PollReportsEachEndOnceAndLeavesTheRunningAlone) {
  ProcessSupervisor s;
  s.Start("quick", Sh("exit 0"));
  s.Start("hangs", Sh("sleep 30"));
  std::vector<size_t> ended;
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (ended.empty() && std::chrono::steady_clock::now() < until) {
    ended = s.Poll();
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(ended, std::vector<size_t>{0});
  EXPECT_TRUE(ExitedCleanly(s.children()[0].status));
  EXPECT_FALSE(s.children()[1].exited);
  // The hanging one is stopped by SIGTERM within the grace period: nobody had to be killed.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(s.StopAll(5000ms).empty());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 4000ms);
  ASSERT_TRUE(s.children()[1].exited);
  EXPECT_TRUE(WIFSIGNALED(s.children()[1].status));
  EXPECT_EQ(WTERMSIG(s.children()[1].status), SIGTERM);
}

TEST(Supervisor, AChildKilledByASignalIsDescribedByIt) {
  ProcessSupervisor s;
  s.Start("killed", Sh("sleep 30"));
  s.Signal(0, SIGKILL);
  ASSERT_TRUE(WaitAll(s, 5000ms));
  EXPECT_TRUE(WIFSIGNALED(s.children()[0].status));
  EXPECT_EQ(DescribeExit(s.children()[0].status), "killed by signal 9 (Killed)");
}

TEST(Supervisor, AChildThatIgnoresSigtermIsKilledAfterTheGracePeriod) {
  ProcessSupervisor s;
  // The shell ignores TERM and waits on a child that ignores it too.
  s.Start("stubborn", Sh("trap '' TERM; sleep 30 & wait; sleep 30"));
  std::this_thread::sleep_for(200ms);  // let the trap be set
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(s.StopAll(300ms), std::vector<std::string>{"stubborn"});
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 300ms);
  EXPECT_TRUE(WIFSIGNALED(s.children()[0].status));
  EXPECT_EQ(WTERMSIG(s.children()[0].status), SIGKILL);
}

TEST(Supervisor, AMissingExecutableExits127) {
  ProcessSupervisor s;
  s.Start("missing", {"/nonexistent/crest-nothing"});
  ASSERT_TRUE(WaitAll(s, 5000ms));
  EXPECT_EQ(DescribeExit(s.children()[0].status), "exit status 127");
}

// The CPU of each child's threads, as the process CPU clock counts it: a child that spins has
// used about the wall time so far on its one thread, one that sleeps almost nothing.
TEST(Supervisor, ThreadCpuIsEachChildsThreadsAndAddsUpToItsProcessClock) {
  ProcessSupervisor s;
  s.Start("spins", Sh("while :; do :; done"));
  s.Start("sleeps", Sh("sleep 30"));
  std::this_thread::sleep_for(400ms);
  const auto threads = s.RunningThreadCpu();
  const double process_clocks = s.RunningCpuS();
  ASSERT_EQ(threads.size(), 2u);
  EXPECT_EQ(threads[0].process, "spins");
  EXPECT_EQ(threads[1].process, "sleeps");
  double sum = 0.0;
  for (const auto& t : threads) {
    EXPECT_EQ(t.thread, "main") << t.process;
    EXPECT_EQ(t.threads, 1) << t.process;
    EXPECT_GE(t.switches, 1u) << t.process;
    sum += t.cpu_s;
  }
  // A 2-core host shared with other tests gives the spinner a good part of 0.4 s, at least.
  EXPECT_GT(threads[0].cpu_s, 0.05);
  EXPECT_LT(threads[1].cpu_s, 0.05);
  // The clocks were read just after the threads: the spinner ran on for that long, no more.
  EXPECT_GE(process_clocks, sum);
  EXPECT_LT(process_clocks - sum, 0.02);
  s.StopAll(5000ms);
  EXPECT_TRUE(s.RunningThreadCpu().empty()) << "the ended are not counted";
}

TEST(Supervisor, RunCaptureSeparatesStdoutAndStderr) {
  std::string out, err;
  EXPECT_EQ(RunCapture(Sh("echo out; echo err >&2; exit 4"), &out, &err), 4);
  EXPECT_EQ(out, "out\n");
  EXPECT_EQ(err, "err\n");
}

}  // namespace
}  // namespace crest::runtime
