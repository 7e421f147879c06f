#pragma once
// Thread scheduling of a realtime process: the loop's threads (the rate loop, and the threads a
// driver starts through RealtimeThreads) at the deployment's SCHED_FIFO priority and on its CPU
// set, the middleware's threads (where components step on their DDS inputs) one below them.

#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "runtime/deploy.hpp"

namespace crest::runtime {

// The calling thread to SCHED_FIFO at priority 1..99, or back to the normal scheduler for 0; 0 when
// done, else the error (EPERM without root or CAP_SYS_NICE).
int SetThreadPriority(int priority) noexcept;

// The SCHED_FIFO priority of a deployment's middleware threads: one below the rate loop's (at
// least 1), so that the rate loop preempts them and nothing at normal priority does (a browser on
// the same host, a build); 0 (the normal scheduler) in lockstep or without a priority.
int MiddlewarePriority(const DeploySpec& deploy) noexcept;

// How a realtime deployment's loop threads run: realtime.priority and realtime.cpus of the deploy
// file; the normal scheduler on any CPU in lockstep.
struct ThreadScheduling {
  int priority = 0;       // SCHED_FIFO 1..99; 0: the normal scheduler
  std::vector<int> cpus;  // the CPUs it may run on; empty: any
};
ThreadScheduling LoopScheduling(const DeploySpec& deploy);

// The scheduling to the calling thread (CPU set first, then priority), and no timer slack. "" when
// all of it was applied, else what was not, and why ("SCHED_FIFO priority 80 not permitted
// (Operation not permitted)"): the thread runs on as it was in that respect. Start-up only.
std::string ApplyScheduling(const ThreadScheduling& scheduling);

// What of the scheduling this process may not have, tried on a short-lived thread ("" when all of
// it is permitted): what crest launch warns about before the run.
std::string SchedulingRefusedHere(const ThreadScheduling& scheduling);

// "SCHED_FIFO priority 80, CPUs 1", "the normal scheduler".
std::string Describe(const ThreadScheduling& scheduling);

// The driver API's way to make a thread (devices/driver_plugin.hpp): a driver's own clock or
// acquisition thread is part of the loop, so it runs as the rate loop does. A copy may be kept past
// Open (the driver's Start makes its threads).
class RealtimeThreads {
 public:
  RealtimeThreads() = default;
  explicit RealtimeThreads(ThreadScheduling scheduling) : scheduling_(std::move(scheduling)) {}
  // A thread named `name` (the first 15 characters, as ps and crest launch's CPU figures show it)
  // that applies the scheduling and runs body. What was not permitted is logged as a warning (the
  // process's log), what was applied as info.
  std::thread Start(std::string name, std::function<void()> body) const;
  const ThreadScheduling& scheduling() const noexcept { return scheduling_; }

 private:
  ThreadScheduling scheduling_;
};

// While it lives the calling thread runs at SCHED_FIFO priority (nothing changes for 0, or when it
// is not permitted), and every thread it creates inherits that: a DDS participant's receive
// threads, a Fast DDS reader's data-sharing listener. Then the normal scheduler again.
class ScopedPriority {
 public:
  explicit ScopedPriority(int priority) noexcept
      : raised_(priority > 0 && SetThreadPriority(priority) == 0) {}
  ~ScopedPriority() {
    if (raised_) SetThreadPriority(0);
  }
  ScopedPriority(const ScopedPriority&) = delete;
  ScopedPriority& operator=(const ScopedPriority&) = delete;
  bool raised() const noexcept { return raised_; }

 private:
  bool raised_;
};

}  // namespace crest::runtime
