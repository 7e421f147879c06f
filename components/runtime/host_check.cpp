#include "runtime/host_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <stdexcept>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "io/json_util.hpp"
#include "io/strict_yaml.hpp"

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

namespace crest::runtime {

TimingNeed TimingNeedOf(double rate_hz, double lateness_p999_us, double lateness_max_us,
                        double e2d_p999_us, double e2d_max_us, double seconds) {
  const double period_us = 1e6 / rate_hz;
  TimingNeed need;
  need.latency_budget_samples =
      std::max(1, static_cast<int>(std::ceil((lateness_p999_us + e2d_p999_us) / period_us)));
  need.stall_us = lateness_max_us + e2d_max_us;
  need.deadline_periods =
      std::max(10, static_cast<int>(std::ceil(2.0 * need.stall_us / period_us)));
  need.seconds = seconds;
  return need;
}

std::filesystem::path HostTimingFile() {
  if (const char* d = std::getenv("CREST_STATE_DIR"); d && *d)
    return std::filesystem::path(d) / "host-timing.json";
  if (const char* d = std::getenv("XDG_STATE_HOME"); d && *d)
    return std::filesystem::path(d) / "crest/host-timing.json";
  const char* home = std::getenv("HOME");
  return std::filesystem::path(home && *home ? home : "/tmp") /
         ".local/state/crest/host-timing.json";
}

namespace {

nlohmann::json ReadTimingFile(std::string* problem) {
  const std::filesystem::path file = HostTimingFile();
  if (!std::filesystem::exists(file)) return nlohmann::json::object();  // never measured here
  nlohmann::json j;
  try {
    j = io::ParseJson(ReadTextFile(file), file.string());
  } catch (const InvalidSpec&) {
  }
  if (!j.is_object()) {
    if (problem) *problem = file.string() + " is not a JSON object: the host's timing is not known";
    return nlohmann::json::object();
  }
  return j;
}

std::string RateKey(double rate_hz) { return FormatNumber(rate_hz); }

}  // namespace

void SaveTimingNeed(const std::string& deploy_name, double rate_hz, const TimingNeed& need) {
  nlohmann::json all = ReadTimingFile(nullptr);
  all[deploy_name][RateKey(rate_hz)][need.bus] = {
      {"latency_budget_samples", need.latency_budget_samples},
      {"deadline_periods", need.deadline_periods},
      {"stall_us", need.stall_us},
      {"seconds", need.seconds}};
  io::WriteFileAtomically(HostTimingFile(), all.dump(2) + "\n");
}

std::vector<TimingNeed> LoadTimingNeeds(const std::string& deploy_name, double rate_hz,
                                        std::string* problem) {
  const nlohmann::json all = ReadTimingFile(problem);
  std::vector<TimingNeed> needs;
  const auto d = all.find(deploy_name);
  if (d == all.end() || !d->is_object()) return needs;
  const auto r = d->find(RateKey(rate_hz));
  if (r == d->end() || !r->is_object()) return needs;
  for (const auto& [bus, j] : r->items()) {
    if (!j.is_object()) continue;
    TimingNeed n;
    n.bus = bus;
    n.latency_budget_samples = j.value("latency_budget_samples", 1);
    n.deadline_periods = j.value("deadline_periods", 10);
    n.stall_us = j.value("stall_us", 0.0);
    n.seconds = j.value("seconds", 0.0);
    needs.push_back(n);
  }
  return needs;
}

std::vector<std::string> TimingWarnings(const std::string& deploy_name, double rate_hz,
                                        int deadline_periods, int watchdog_periods,
                                        int latency_budget_samples) {
  std::string problem;
  const std::vector<TimingNeed> needs = LoadTimingNeeds(deploy_name, rate_hz, &problem);
  std::vector<std::string> warnings;
  if (!problem.empty()) warnings.push_back(problem);
  if (needs.empty()) return warnings;
  const TimingNeed* worst_stall = &needs.front();
  const TimingNeed* worst_budget = &needs.front();
  for (const TimingNeed& n : needs) {
    if (n.deadline_periods > worst_stall->deadline_periods) worst_stall = &n;
    if (n.latency_budget_samples > worst_budget->latency_budget_samples) worst_budget = &n;
  }
  const std::string where =
      " at " + FormatNumber(rate_hz) + " Hz on this host (crest bench realtime, ";
  const auto from = [&](const TimingNeed& n) {
    return where + FormatNumber(n.seconds) + " s on " + n.bus + ", longest stall " +
           FormatFixed(n.stall_us / 1e3, 2) + " ms)";
  };
  const auto shorter = [&](const std::string& what, int have) {
    if (have < worst_stall->deadline_periods)
      warnings.push_back(what + " = " + std::to_string(have) + " is shorter than the " +
                         std::to_string(worst_stall->deadline_periods) + " periods " + deploy_name +
                         " needs" + from(*worst_stall) + ": a stall like it trips the stage");
  };
  shorter("deadline_periods", deadline_periods);
  if (watchdog_periods > 0) shorter("the actuator's watchdog_periods", watchdog_periods);
  if (latency_budget_samples < worst_budget->latency_budget_samples)
    warnings.push_back("latency_budget_samples = " + std::to_string(latency_budget_samples) +
                       " is below the " + std::to_string(worst_budget->latency_budget_samples) +
                       " samples its commands need" + from(*worst_budget) +
                       ": more than one tick in a thousand holds the value before");
  return warnings;
}

}  // namespace crest::runtime
