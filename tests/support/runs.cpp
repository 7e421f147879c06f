#include "support/runs.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

#include "support/run_command.hpp"

namespace crest::test {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

std::vector<std::vector<std::string>> Csv(const std::string& file) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream s(line);
    for (std::string f; std::getline(s, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

size_t Lines(const std::string& file) {
  std::ifstream in(file);
  return static_cast<size_t>(
      std::count(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>(), '\n'));
}

std::string Text(const std::string& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Variant(const std::string& deploy, const std::string& out,
                    const std::vector<std::pair<std::string, std::string>>& replace) {
  std::string text = Text(kDeploy + "/" + deploy);
  for (const auto& [from, to] : replace) {
    EXPECT_NE(text.find(from), std::string::npos) << from;
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
      text.replace(at, from.size(), to);
  }
  for (const std::string key : {"qos_dir: qos", ": params/"}) {
    for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
      const std::string absolute = key == std::string("qos_dir: qos")
                                       ? "qos_dir: " + kDeploy + "/qos"
                                       : ": " + kDeploy + "/params/";
      text.replace(at, key.size(), absolute);
      at += absolute.size() - 1;
    }
  }
  std::ofstream(out) << text;
  return out;
}

pid_t StartRealtimeRun(const std::string& dir, int domain, const std::string& process,
                       double duration_s, const std::string& run_id,
                       const std::string& deploy_file) {
  RunCommand("(" CREST_EXECUTABLE " launch " + deploy_file + " --domain " + std::to_string(domain) +
             " --duration-s " + std::to_string(duration_s) +
             (run_id.empty() ? "" : " --run-id " + run_id) + " --record " + dir +
             "/loop.csv --run-dir " + dir + " > " + dir + "/out 2>&1; echo $? > " + dir +
             "/rc) > /dev/null 2>&1 &");
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (Lines(dir + "/loop.csv.partial") < 4000 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(20ms);
  if (Lines(dir + "/loop.csv.partial") < 4000) return 0;
  // The bracket keeps the pattern from matching the shell that runs pgrep: pids wrap here
  // (pid_max 32768), and the shell's may be the lower one.
  const auto pid = RunCommand("pgrep -f -- '--proces[s] " + process + " --domain " +
                              std::to_string(domain) + " '");
  return pid.exit_code == 0 ? static_cast<pid_t>(std::stol(pid.out)) : 0;
}

void ExpectForgedStatusesOfAllFiveNamed(const std::string& out) {
  const size_t failed = out.find("FAILED: component_status: ");
  ASSERT_NE(failed, std::string::npos) << out;
  // The summary's words (the processes' logs name what they had refused by then).
  const size_t at =
      out.find(" statuses not sealed by the process they name were dropped (claiming ", failed);
  ASSERT_NE(at, std::string::npos) << out;
  const std::string claimed = out.substr(at, out.find(')', at) - at);
  for (const char* c : {"plant_emulator", "encoder_acquisition", "reset_controller",
                        "actuator_output", "frequency_identifier"})
    EXPECT_NE(claimed.find(c), std::string::npos) << c << ": " << claimed;
}

std::string RunPartition(const std::string& dir) {
  const std::string text = Text(dir + "/launch.json");
  const std::string key = "\"partition\": \"";
  const size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos) << dir << "/launch.json: " << text;
  if (at == std::string::npos) return "none";
  return text.substr(at + key.size(), text.find('"', at + key.size()) - at - key.size());
}

std::string TolerantRealtime(const std::string& dir) {
  std::string actuator = Text(kDeploy + "/params/realtime/actuator_output.yaml");
  const std::string watchdog = "watchdog_periods: 1000";
  EXPECT_NE(actuator.find(watchdog), std::string::npos);
  actuator.replace(actuator.find(watchdog), watchdog.size(), "watchdog_periods: 2000");
  std::ofstream(dir + "/tolerant_actuator.yaml") << actuator;
  return Variant("local-realtime.yaml", dir + "/tolerant.yaml",
                 {{"deadline_periods: 800", "deadline_periods: 2000"},
                  {"actuator_output: params/realtime/actuator_output.yaml",
                   "actuator_output: " + dir + "/tolerant_actuator.yaml"}});
}

std::string WaitForExitCode(const std::string& dir) {
  const auto until = std::chrono::steady_clock::now() + 50s;
  while (!fs::exists(dir + "/rc") && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(20ms);
  std::this_thread::sleep_for(50ms);
  return Text(dir + "/rc");
}

StalledRun RunWithTheControllerStalled(const std::string& dir, int domain,
                                       const std::string& deploy_file) {
  const pid_t controller = StartRealtimeRun(dir, domain, "controller", 30.0, "", deploy_file);
  if (controller <= 0 || kill(controller, SIGSTOP) != 0) return {"", Text(dir + "/out")};
  std::this_thread::sleep_for(500ms);
  kill(controller, SIGCONT);
  const std::string exit_code = WaitForExitCode(dir);
  return {exit_code, Text(dir + "/out")};
}

size_t FirstSafeTick(const std::vector<std::vector<std::string>>& ticks) {
  for (size_t i = 0; i < ticks.size(); ++i)
    if (ticks[i].size() > 4 && ticks[i][4] != "0") return i;
  return 0;
}

TwoHosts::TwoHosts() {
  const std::string id = std::to_string(getpid() % 100000);
  a_ = "crest-stage-" + id, b_ = "crest-analysis-" + id;
  va_ = "cst" + id;
  run_id_ = "two-hosts-test-" + id;
  const std::string& va = va_;
  const std::string vb = "can" + id;
  ok_ = RunCommand("ip netns add " + a_ + " && ip netns add " + b_ + " && ip link add " + va +
                   " type veth peer name " + vb + " && ip link set " + va + " netns " + a_ +
                   " && ip link set " + vb + " netns " + b_ + " && ip -n " + a_ + " addr add " +
                   kStage + "/24 dev " + va + " && ip -n " + b_ + " addr add " + kAnalysis +
                   "/24 dev " + vb + " && ip -n " + a_ + " link set " + va + " up && ip -n " + b_ +
                   " link set " + vb + " up && ip -n " + a_ + " link set lo up && ip -n " + b_ +
                   " link set lo up")
            .exit_code == 0;
}

TwoHosts::~TwoHosts() {
  RunCommand("ip netns del " + a_ + " 2>/dev/null; ip netns del " + b_ + " 2>/dev/null");
}

std::string TwoHosts::RealtimeLab(
    const std::string& dir, const std::vector<std::pair<std::string, std::string>>& addresses) {
  return Variant("lab-two-hosts-realtime.yaml", dir + "/lab.yaml", {addresses[0], addresses[1]});
}

bool TwoHosts::Cut() const {
  return RunCommand("ip -n " + a_ + " link set " + va_ + " down").exit_code == 0;
}

PlantAgreement AgainstPlant(const std::string& plant_csv,
                            const std::function<std::complex<double>(double hz)>& reference) {
  PlantAgreement a;
  const auto rows = Csv(plant_csv);  // without its header
  a.lines = rows.size();
  for (const auto& row : rows) {
    const double hz = std::stod(row[0]);
    const std::complex<double> measured =
        std::polar(std::pow(10.0, std::stod(row[1]) / 20.0), std::stod(row[2]) * M_PI / 180.0);
    const std::complex<double> ratio = measured / reference(hz);
    a.worst_db = std::max(a.worst_db, std::abs(20.0 * std::log10(std::abs(ratio))));
    a.worst_deg = std::max(a.worst_deg, std::abs(std::arg(ratio)) * 180.0 / M_PI);
  }
  return a;
}

}  // namespace crest::test
