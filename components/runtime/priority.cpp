#include "runtime/priority.hpp"

#include <pthread.h>

#include <algorithm>

namespace crest::runtime {

int SetThreadPriority(int priority) noexcept {
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), priority > 0 ? SCHED_FIFO : SCHED_OTHER, &sp);
}

int MiddlewarePriority(const DeploySpec& deploy) noexcept {
  if (deploy.mode != transport::Mode::kRealtime || deploy.realtime.priority <= 0) return 0;
  return std::max(1, deploy.realtime.priority - 1);
}

}  // namespace crest::runtime
