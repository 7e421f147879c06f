#pragma once
// Thread scheduling of a realtime process: the rate loop at the deployment's SCHED_FIFO priority,
// the middleware's threads (where components step on their DDS inputs) one below it.

#include "runtime/deploy.hpp"

namespace crest::runtime {

// The calling thread to SCHED_FIFO at priority 1..99, or back to the normal scheduler for 0; 0 when
// done, else the error (EPERM without root or CAP_SYS_NICE).
int SetThreadPriority(int priority) noexcept;

// The SCHED_FIFO priority of a deployment's middleware threads: one below the rate loop's (at
// least 1), so that the rate loop preempts them and nothing at normal priority does (a browser on
// the same host, a build); 0 (the normal scheduler) in lockstep or without a priority.
int MiddlewarePriority(const DeploySpec& deploy) noexcept;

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
