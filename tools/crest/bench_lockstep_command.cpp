// crest bench lockstep [--deploy deploy/local.yaml] [--runs N] [--buses ...] [--no-floor] [--json]
//
// Lockstep throughput: simulated samples per wall-clock second of the deployment, distributed
// (crest launch, once per bus choice) and in one process (the loop of crest simulate, no bus).
// Distributed runs report two figures: "running", from the first loop-signal block to the last,
// and "with start-up", the whole launch including DDS discovery. Medians over --runs. Beside
// them, the raw-UDP floor of the same lockstep (crest-udp-floor --lockstep-ahead: the
// deployment's processes passing the same payloads over plain sockets, with as many samples in
// flight as the emulator keeps: its plant's delay plus the latency budget, plus one), and each
// bus's running figure as a fraction of it.
// Targets: in-process at least 1000x real time at 20 kHz (issue 5); distributed on Cyclone DDS at
// least 20 000 samples/s running, real time at 20 kHz (issue 17; 5000/s before). The load average
// is printed beside each figure.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/cli.hpp"
#include "crest/udp_floor.hpp"
#include "plant_emulator/emulator_core.hpp"
#include "registry/registry.hpp"
#include "runtime/deploy.hpp"
#include "runtime/supervisor.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::cli {
namespace {

struct LockstepBenchOptions {
  std::string deploy = "deploy/local.yaml";
  int runs = 3;
  std::vector<std::string> buses{"cyclonedds", "fastdds", "mixed"};
  int domain = 210;
  bool floor = true, json = false;
};

constexpr double kDistributedTarget = 20000.0;  // samples/s running: real time at 20 kHz

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// "mixed": the processes alternate between the vendors, every hop crossing them.
std::string BusArgument(const std::string& bus, const runtime::DeploySpec& spec) {
  if (bus != "mixed") return bus;
  std::string s;
  int i = 0;
  for (const auto& h : spec.hosts)
    for (const auto& p : h.processes)
      s += (s.empty() ? "" : ",") + p.name + "=" + (i++ % 2 ? "cyclonedds" : "fastdds");
  return s;
}

nlohmann::json LaunchOnce(const std::string& deploy, const std::string& bus, int domain) {
  char dir[] = "/tmp/crest-bench-XXXXXX";
  if (!mkdtemp(dir)) throw std::runtime_error("cannot create a run folder in /tmp");
  std::string out;
  const int status =
      runtime::RunCapture({runtime::SelfExecutable().string(), "launch", deploy, "--bus", bus,
                           "--domain", std::to_string(domain), "--run-dir", dir, "--json"},
                          &out);
  std::filesystem::remove_all(dir);
  nlohmann::json j = nlohmann::json::parse(out, nullptr, false);
  if (status != 0 || !j.is_object() || !j.value("ok", false)) {
    throw std::runtime_error(
        "crest launch " + deploy + " --bus " + bus + " failed" +
        (j.is_object() && j["failure"].is_string() ? ": " + j["failure"].get<std::string>() : ""));
  }
  return j;
}

// One run of the lockstep floor: its samples per wall-clock second.
double FloorOnce(const runtime::DeploySpec& spec, int ahead) {
  std::string out, err;
  const int status = runtime::RunCapture(
      {FloorExecutable().string(), "--rate-hz", FormatNumber(spec.sample_rate_hz), "--seconds",
       FormatNumber(spec.duration_s), "--lockstep-ahead", std::to_string(ahead), "--processes",
       FloorProcesses(spec)},
      &out, &err);
  const nlohmann::json j = nlohmann::json::parse(out, nullptr, false);
  if (status != 0 || !j.is_object() || !j["samples_per_s"].is_number())
    throw std::runtime_error("crest-udp-floor --lockstep-ahead " + std::to_string(ahead) +
                             " failed (exit " + std::to_string(status) + "): " + err);
  return j["samples_per_s"].get<double>();
}

int RunLockstepBench(const LockstepBenchOptions& o) {
  const runtime::DeploySpec spec = runtime::LoadDeploy(o.deploy, components::CrestCatalog());
  if (spec.mode != transport::Mode::kLockstep)
    throw InvalidSpec(o.deploy + ": mode is not lockstep");
  if (o.runs < 1) throw InvalidSpec("--runs " + std::to_string(o.runs) + ": at least 1");
  if (o.floor) FloorExecutable();  // found before anything runs
  const double fs = spec.sample_rate_hz;
  const uint64_t samples = spec.Samples(spec.duration_s);
  nlohmann::json result = {{"deploy", o.deploy},
                           {"samples", samples},
                           {"sample_rate_hz", fs},
                           {"runs", o.runs},
                           {"load_average_before", LoadAverage()}};

  // In one process: the loop crest simulate runs, without recording.
  const studies::LoopSetup setup = studies::SetupFromDeploy(spec);
  std::vector<double> sim_rates;
  double checksum = 0.0;
  for (int r = 0; r < o.runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    studies::SimulateLoop(setup, samples, {}, false, [&](std::span<const crone::LoopSample> block) {
      checksum += block.back().y;  // keeps the loop from being optimised away
    });
    sim_rates.push_back(
        static_cast<double>(samples) /
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  const double sim = Median(sim_rates);
  result["simulate"] = {{"samples_per_s", sim},
                        {"realtime_factor", sim / fs},
                        {"target_realtime_factor", 1000.0},
                        {"meets_target", sim / fs >= 1000.0},
                        {"load_average", LoadAverage()},
                        {"checksum", checksum}};

  // The floor: as many samples in flight as crest's emulator keeps (PlantEmulator::PublishAhead).
  const int ahead =
      components::EmulatorCore(setup.emulator, fs).lockstep_ahead(spec.latency_budget_samples) + 1;
  std::vector<double> floor_rates;
  for (int r = 0; o.floor && r < o.runs; ++r) floor_rates.push_back(FloorOnce(spec, ahead));
  const double floor = Median(floor_rates);
  if (o.floor) {
    result["udp_floor"] = {{"samples_per_s", floor},
                           {"in_flight", ahead},
                           {"processes", FloorProcesses(spec)},
                           {"min", *std::min_element(floor_rates.begin(), floor_rates.end())},
                           {"max", *std::max_element(floor_rates.begin(), floor_rates.end())},
                           {"load_average", LoadAverage()}};
  }

  nlohmann::json distributed = nlohmann::json::array();
  int domain = o.domain;
  for (const std::string& bus : o.buses) {
    std::vector<double> running, whole;
    for (int r = 0; r < o.runs; ++r) {
      const nlohmann::json j = LaunchOnce(o.deploy, BusArgument(bus, spec), domain++);
      running.push_back(j.value("run_samples_per_s", 0.0));
      whole.push_back(j.value("samples_per_s", 0.0));
    }
    const double run_rate = Median(running);
    distributed.push_back({{"bus", bus},
                           {"running_samples_per_s", run_rate},
                           {"with_startup_samples_per_s", Median(whole)},
                           {"running_min", *std::min_element(running.begin(), running.end())},
                           {"running_max", *std::max_element(running.begin(), running.end())},
                           {"target_samples_per_s", kDistributedTarget},
                           {"meets_target", run_rate >= kDistributedTarget},
                           {"load_average", LoadAverage()}});
    if (o.floor) distributed.back()["fraction_of_floor"] = run_rate / floor;
  }
  result["distributed"] = distributed;

  if (o.json) {
    std::cout << result.dump(2) << "\n";
    return kOk;
  }
  std::cout << "lockstep throughput of " << o.deploy << ", " << samples << " samples at " << fs
            << " Hz, median of " << o.runs << " runs\n";
  std::cout << std::fixed << std::setprecision(0);
  std::cout << "  in one process (crest simulate)  " << std::setw(10) << sim
            << " samples/s  = " << sim / fs
            << "x real time (target 1000x: " << (sim / fs >= 1000.0 ? "met" : "NOT met")
            << "), load average " << result["simulate"]["load_average"].get<std::string>() << "\n";
  if (o.floor) {
    std::cout << "  udp floor, " << std::left << std::setw(22)
              << (std::to_string(ahead) + " in flight") << std::right << std::setw(10) << floor
              << " samples/s (" << result["udp_floor"]["min"].get<double>() << " - "
              << result["udp_floor"]["max"].get<double>() << "), load average "
              << result["udp_floor"]["load_average"].get<std::string>() << "\n";
  }
  for (const auto& d : distributed) {
    std::cout << "  distributed, " << std::left << std::setw(19) << d["bus"].get<std::string>()
              << std::right << std::setw(10) << d["running_samples_per_s"].get<double>()
              << " samples/s running (" << d["running_min"].get<double>() << " - "
              << d["running_max"].get<double>() << "), "
              << d["with_startup_samples_per_s"].get<double>() << " with start-up (target "
              << kDistributedTarget
              << " running: " << (d["meets_target"].get<bool>() ? "met" : "NOT met") << ")";
    if (o.floor)
      std::cout << std::setprecision(2) << ", " << d["fraction_of_floor"].get<double>()
                << " of the floor" << std::setprecision(0);
    std::cout << ", load average " << d["load_average"].get<std::string>() << "\n";
  }
  return kOk;
}

}  // namespace

void AddBenchLockstepCommand(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<LockstepBenchOptions>();
  CLI::App* cmd = bench.add_subcommand(
      "lockstep", "Lockstep throughput: crest launch per bus, and crest simulate's loop");
  cmd->add_option("--deploy", o->deploy, "a lockstep deploy file (default deploy/local.yaml)");
  cmd->add_option("--runs", o->runs, "runs per figure (the median is printed)")
      ->check(Within(1, 100));
  cmd->add_option("--buses", o->buses, "cyclonedds, fastdds, mixed (processes alternating vendors)")
      ->delimiter(',');
  cmd->add_option("--domain", o->domain, "first DDS domain id (one per run)")
      ->check(Within(0, kMaxDomainId));
  cmd->add_flag("!--no-floor", o->floor, "without the raw-UDP floor of the same lockstep");
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->callback([o, exit_code] {
    *exit_code = Guard("bench lockstep", [&] { return RunLockstepBench(*o); });
  });
}

}  // namespace crest::cli
