#pragma once
// What a realtime process can find out about its host at start, and says when it is missing: the
// CPU frequency governor (a loop woken every 50 us pays for every frequency ramp), cores isolated
// from the scheduler (isolcpus=), a PREEMPT_RT kernel. Read from sysfs; deploy/README.md, "Tuning
// a real-time host", says what to set.
//
//   for (const HostFinding& f : CheckRealtimeHost()) (f.ok ? log.info : log.warn)("{}", f.text);
#include <filesystem>
#include <string>
#include <vector>

namespace crest::runtime {

struct HostFinding {
  bool ok = false;   // as a real-time host wants it (or not knowable here: said so)
  std::string text;  // what was found, and what to do when it is not ok
};

// sys: the sysfs root (a test passes a tree of its own).
std::vector<HostFinding> CheckRealtimeHost(const std::filesystem::path& sys = "/sys");

}  // namespace crest::runtime
