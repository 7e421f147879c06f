#pragma once
// What a realtime process can find out about its host at start, and says when it is missing: the
// CPU frequency governor (a loop woken every 50 us pays for every frequency ramp), cores isolated
// from the scheduler (isolcpus=), a PREEMPT_RT kernel. Read from sysfs; deploy/README.md, "Tuning
// a real-time host", says what to set.
//
//   for (const HostFinding& f : CheckRealtimeHost()) (f.ok ? log.info : log.warn)("{}", f.text);
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace crest::runtime {

struct HostFinding {
  bool ok = false;   // as a real-time host wants it (or not knowable here: said so)
  std::string text;  // what was found, and what to do when it is not ok
};

// sys: the sysfs root (a test passes a tree of its own).
std::vector<HostFinding> CheckRealtimeHost(const std::filesystem::path& sys = "/sys");

// What a realtime deployment's timing must allow on this host, from the tail crest bench realtime
// measured here (deploy/README.md, "Sizing the watchdog"). With T the period, over a run:
//   latency_budget_samples  ceil((wake-up lateness p99.9 + encoder-to-drive p99.9) / T), at least
//                           1: sample k's command is at the stage before tick k + D but for about
//                           one tick in a thousand (the stage holds the value before);
//   deadline_periods        ceil(2 x (wake-up lateness max + encoder-to-drive max) / T), at least
//                           10: twice the longest stall seen passes without a trip (the stage's
//                           ticks in a row without their command); the actuator's watchdog_periods
//                           the same (periods without a command).
// A longer measuring run sees a longer tail: the figures say how long theirs was.
struct TimingNeed {
  int latency_budget_samples = 1;
  int deadline_periods = 10;
  double stall_us = 0.0;  // the longest stall seen: wake-up max + encoder-to-drive max
  double seconds = 0.0;   // of the run measured
  std::string bus;        // the one it was measured on (the worst of those run)
};
TimingNeed TimingNeedOf(double rate_hz, double lateness_p999_us, double lateness_max_us,
                        double e2d_p999_us, double e2d_max_us, double seconds);

// Where the needs measured on this host are kept: $CREST_STATE_DIR/host-timing.json, else
// $XDG_STATE_HOME/crest/..., else ~/.local/state/crest/...
std::filesystem::path HostTimingFile();
// Kept by deployment name, rate and bus (a new measurement replaces the one before it). Throws
// InvalidSpec naming the file when it cannot be written (io::WriteFileAtomically).
void SaveTimingNeed(const std::string& deploy_name, double rate_hz, const TimingNeed& need);
// Those kept for this deployment at this rate, one a bus; none if never measured (or the file
// cannot be read: said in *problem).
std::vector<TimingNeed> LoadTimingNeeds(const std::string& deploy_name, double rate_hz,
                                        std::string* problem = nullptr);

// What crest launch warns about: the deployment's deadline_periods, the actuator's watchdog_periods
// and latency_budget_samples against the needs measured on this host (none: nothing to say).
std::vector<std::string> TimingWarnings(const std::string& deploy_name, double rate_hz,
                                        int deadline_periods, int watchdog_periods,
                                        int latency_budget_samples);

}  // namespace crest::runtime
