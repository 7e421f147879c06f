#include "runtime/host_check.hpp"

#include <fstream>
#include <map>
#include <regex>

namespace crest::runtime {

namespace {

// The first line of a sysfs file, or "" when it cannot be read.
std::string FirstLine(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line;
}

}  // namespace

std::vector<HostFinding> CheckRealtimeHost(const std::filesystem::path& sys) {
  namespace fs = std::filesystem;
  std::vector<HostFinding> found;
  const fs::path cpus = sys / "devices/system/cpu";
  // Each CPU's governor, grouped: "cpu0, cpu1: powersave".
  std::map<std::string, std::string> governors;  // cpu -> governor
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(cpus, ec)) {
    const std::string name = e.path().filename().string();
    if (!std::regex_match(name, std::regex("cpu[0-9]+"))) continue;
    const std::string g = FirstLine(e.path() / "cpufreq/scaling_governor");
    if (!g.empty()) governors[name] = g;
  }
  if (governors.empty()) {
    found.push_back({true, "CPU governor: no cpufreq here (a VM, or a fixed clock): not checked"});
  } else {
    std::string slow;
    for (const auto& [cpu, g] : governors)
      if (g != "performance") slow += (slow.empty() ? "" : ", ") + cpu + " " + g;
    found.push_back(slow.empty()
                        ? HostFinding{true, "CPU governor: performance on every CPU"}
                        : HostFinding{false, "CPU governor: " + slow +
                                                 ", not performance: wake-ups wait for the "
                                                 "clock to ramp up (cpupower frequency-set -g "
                                                 "performance)"});
  }
  const std::string isolated = FirstLine(cpus / "isolated");
  found.push_back(isolated.empty()
                      ? HostFinding{false,
                                    "isolated cores: none: the loop shares its cores with "
                                    "everything else (isolcpus=, nohz_full= on the kernel "
                                    "command line; taskset the loop's processes onto them)"}
                      : HostFinding{true, "isolated cores: " + isolated});
  found.push_back(FirstLine(sys / "kernel/realtime") == "1"
                      ? HostFinding{true, "kernel: PREEMPT_RT"}
                      : HostFinding{false,
                                    "kernel: not PREEMPT_RT: a long kernel section can delay a "
                                    "wake-up by milliseconds (linux-image-rt-amd64)"});
  return found;
}

}  // namespace crest::runtime
