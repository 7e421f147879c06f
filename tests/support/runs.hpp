#pragma once
// What the multi-process tests share: reading records, variants of the shipped deploy files, a
// realtime run in the background, and two network namespaces joined by a link.

#include <sys/types.h>

#include <complex>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace crest::test {

inline const std::string kDeploy = CREST_SOURCE_DIR "/deploy";

// The rows of a CSV file after its header, split at commas.
std::vector<std::vector<std::string>> Csv(const std::string& file);
size_t Lines(const std::string& file);
std::string Text(const std::string& file);

// A copy of a deploy file (of deploy/) at out with its relative paths made absolute and some text
// replaced (every occurrence; each must occur, else the test fails).
std::string Variant(const std::string& deploy, const std::string& out,
                    const std::vector<std::pair<std::string, std::string>>& replace);

// A 30 s realtime run of deploy/local-realtime.yaml (or deploy_file) started in the background into
// dir (its output in dir/out, its exit code in dir/rc once it ends), returned once 4000 samples are
// recorded (loop.csv.partial: the record takes its name only when the run is whole), with the pid
// of its process `process`; 0 when the run did not get that far.
pid_t StartRealtimeRun(const std::string& dir, int domain, const std::string& process,
                       double duration_s = 30.0, const std::string& run_id = "",
                       const std::string& deploy_file = kDeploy + "/local-realtime.yaml");
// A launch's output whose run failed on forged statuses: its summary says so and names every one of
// the five components the forger claimed (in the order they came).
void ExpectForgedStatusesOfAllFiveNamed(const std::string& out);

// The DDS partition of the run in dir (its launch.json, written at its start): what a participant
// on the domain sees in discovery, and all an attacker there knows (the run id is a secret).
std::string RunPartition(const std::string& dir);
inline pid_t StartRealtimeRunAndFindTheController(const std::string& dir, int domain) {
  return StartRealtimeRun(dir, domain, "controller");
}
// deploy/local-realtime.yaml with watchdogs and deadlines of 2000 periods (0.5 s) instead of
// 100-200, written to dir/tolerant.yaml: for tests about what is applied, not about timing, on a
// host whose CPU other tests share (starting five processes stalls this 2-core host for tens of
// ms).
std::string TolerantRealtime(const std::string& dir);
// The exit code the background run wrote, waiting up to 50 s for it.
std::string WaitForExitCode(const std::string& dir);

// A realtime run as StartRealtimeRun's whose controller is stopped (SIGSTOP) for 0.5 s once 4000
// samples are recorded and then let go: 2000 periods at 4 kHz, far beyond every watchdog. Returns
// once the run has ended: its exit code ("" when it never got going) and its output.
struct StalledRun {
  std::string exit_code, out;
};
StalledRun RunWithTheControllerStalled(const std::string& dir, int domain,
                                       const std::string& deploy_file = kDeploy +
                                                                        "/local-realtime.yaml");

// The first row of a stage record (emulator_record.csv, dac_record.csv) whose safe column is set,
// or 0 when none is.
size_t FirstSafeTick(const std::vector<std::vector<std::string>>& ticks);

// In a test: skips it, saying what did not run ("the link test did not run"), where the two
// network namespaces of hosts (a TwoHosts) cannot be made.
#define CREST_SKIP_WITHOUT_TWO_HOSTS(hosts, what) \
  if (!(hosts).ok())                              \
  GTEST_SKIP() << "cannot create network namespaces here (needs root and iproute2): the " what

// Two network namespaces joined by a veth pair, with addresses only this test uses; removed (with
// the pair) when it goes out of scope.
class TwoHosts {
 public:
  TwoHosts();
  ~TwoHosts();
  bool ok() const { return ok_; }
  // Takes the stage's end of the link down: nothing passes between the hosts any more.
  bool Cut() const;
  // command run on a host, with the run id both hosts share in its environment (a multi-host
  // run needs one: runtime/status_seal.hpp).
  std::string InStage(const std::string& command) const {
    return "ip netns exec " + a_ + " env CREST_RUN_ID=" + run_id_ + " " + command;
  }
  std::string InAnalysis(const std::string& command) const {
    return "ip netns exec " + b_ + " env CREST_RUN_ID=" + run_id_ + " " + command;
  }
  static constexpr const char* kStage = "10.213.77.1";
  static constexpr const char* kAnalysis = "10.213.77.2";
  // lab-two-hosts.yaml's example addresses to these.
  // lab-two-hosts-realtime.yaml (4 kHz, D = 4: the link's hops, the controller on the analysis
  // host, so that the loop crosses the link), written to dir/lab.yaml.
  // addresses: the two hosts' (default: these namespaces'; 127.0.0.1 for both: one machine).
  static std::string RealtimeLab(
      const std::string& dir,
      const std::vector<std::pair<std::string, std::string>>& addresses = Addresses());
  static std::vector<std::pair<std::string, std::string>> Addresses() {
    return {{"192.168.10.10", kStage}, {"192.168.10.20", kAnalysis}};
  }

 private:
  std::string a_, b_, va_, run_id_;
  bool ok_ = false;
};

// How far a plant.csv (crest identify's: hz, magnitude_db, phase_deg, ...) lies from a reference
// response: the worst |dB| and |deg| over its lines, and how many lines it has.
struct PlantAgreement {
  double worst_db = 0.0, worst_deg = 0.0;
  size_t lines = 0;
};
PlantAgreement AgainstPlant(const std::string& plant_csv,
                            const std::function<std::complex<double>(double hz)>& reference);

}  // namespace crest::test
