#include "runtime/priority.hpp"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cstring>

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

ThreadScheduling LoopScheduling(const DeploySpec& deploy) {
  if (deploy.mode != transport::Mode::kRealtime) return {};
  return {deploy.realtime.priority, deploy.realtime.cpus};
}

std::string ApplyScheduling(const ThreadScheduling& s) {
  // Linux lets a normal thread's timers fire up to 50 us late (timer slack) to batch wake-ups:
  // a whole period at 20 kHz. 1 ns asks for none (SCHED_FIFO threads have none anyway).
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  std::string refused;
  if (!s.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    std::string list;
    for (const int cpu : s.cpus) {
      CPU_SET(cpu, &set);
      if (!list.empty()) list += ',';  // (appended in steps: GCC 12 -O3 -Wrestrict misreads a + b)
      list += std::to_string(cpu);
    }
    if (const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set); rc != 0)
      refused = "CPUs " + list + " not permitted (" + std::strerror(rc) + ")";
  }
  if (s.priority > 0) {
    if (const int rc = SetThreadPriority(s.priority); rc != 0) {
      if (!refused.empty()) refused += ", ";
      refused += "SCHED_FIFO priority " + std::to_string(s.priority) + " not permitted (" +
                 std::strerror(rc) + ")";
    }
  }
  return refused;
}

std::string SchedulingRefusedHere(const ThreadScheduling& scheduling) {
  std::string refused;
  std::thread([&] { refused = ApplyScheduling(scheduling); }).join();
  return refused;
}

std::string Describe(const ThreadScheduling& s) {
  std::string text = s.priority > 0 ? "SCHED_FIFO priority " + std::to_string(s.priority)
                                    : std::string("the normal scheduler");
  for (size_t i = 0; i < s.cpus.size(); ++i) {
    text += i == 0 ? ", CPUs " : ",";
    text += std::to_string(s.cpus[i]);
  }
  return text;
}

std::thread RealtimeThreads::Start(std::string name, std::function<void()> body) const {
  return std::thread([scheduling = scheduling_, name = std::move(name), body = std::move(body)] {
    pthread_setname_np(pthread_self(), name.substr(0, 15).c_str());
    const std::string refused = ApplyScheduling(scheduling);
    if (!refused.empty()) {
      spdlog::warn("thread {}: {}: running at what the process has", name, refused);
    } else if (scheduling.priority > 0 || !scheduling.cpus.empty()) {
      spdlog::info("thread {}: {}", name, Describe(scheduling));
    }
    body();
  });
}

}  // namespace crest::runtime
