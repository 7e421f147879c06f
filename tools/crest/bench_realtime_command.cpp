// crest bench realtime [DEPLOY] [--rates 3000,4000,...] [--buses cyclonedds,fastdds] [--seconds S]
//                      [--no-floor] [--no-cyclictest] [--domain D] [--json]
//
// A realtime deployment (default deploy/local-realtime.yaml) run at each rate (crest launch
// --rate-hz) on each bus, and beside it, at the same rate, budget and priority, in the same run:
//   - the raw-UDP floor loop of the same topology (crest-udp-floor: five small processes passing
//     the same payloads over plain sockets, nothing computed);
//   - cyclictest (Debian rt-tests), the host's own wake-up lateness.
// The floor's processes group its roles as the deployment's processes group the components.
// For each: CPU time per sample summed over the processes while the loop runs (crest: from the
// first loop-signal block to the last; the floor: its whole run), the stage's deadline misses
// (ticks whose drive command, from latency_budget_samples before, had not come) and wake-ups late
// by more than a period, both per million periods, the wake-up lateness and the encoder-to-drive
// latency (p50, p99, p99.9, max). Then the ratios the efficiency issue sets targets for: CPU per
// sample against the floor's (1.5x), wake-up lateness p50 and p99 against cyclictest's (1.5x),
// deadline misses against the host's missed wake-ups (+10 %), and the highest rate at which
// crest and the floor each stay under 1 % deadline misses. Last, what the deployment's timing needs
// on this host from each bus's tail (runtime::TimingNeedOf: latency_budget_samples, and
// deadline_periods and watchdog_periods twice the longest stall), kept where crest launch looks
// (runtime::HostTimingFile) to warn about a deployment that asks for less.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "actuator_output/actuator_params.hpp"
#include "catalog/catalog.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
#include "crest/cli.hpp"
#include "crest/udp_floor.hpp"
#include "registry/launch.hpp"
#include "runtime/deploy.hpp"
#include "runtime/host_check.hpp"
#include "runtime/latency_histogram.hpp"
#include "runtime/supervisor.hpp"

namespace crest::cli {
namespace {

namespace fs = std::filesystem;
using Quantiles = runtime::LatencyHistogram::Quantiles;

struct RealtimeBenchOptions {
  std::string deploy = "deploy/local-realtime.yaml";
  std::vector<double> rates{3000, 4000, 5000, 8000, 10000};
  std::vector<std::string> buses{"cyclonedds"};
  double seconds = 10.0;
  bool floor = true, cyclictest = true, json = false;
  int domain = 186;
};

// The figures of one run of one path at one rate.
struct RunFigures {
  std::string path;  // a bus, "udp floor" or "cyclictest"
  bool measured = false;
  std::string failure;  // the run's failure (its figures are still those it printed)
  uint64_t periods = 0, deadline_misses = 0, missed_wakeups = 0;
  Quantiles lateness, encoder_to_drive;
  double cpu_us_per_sample = NAN;        // while running
  double cpu_us_per_sample_whole = NAN;  // start-up and discovery included (crest runs)
  bool has_deadlines = true;             // cyclictest has none
  // Where the CPU went while running, us a sample: crest by process and thread (with the times a
  // thread was scheduled in, a sample), the floor by process (its thread is "").
  struct Share {
    std::string process, thread;
    double cpu_us = NAN, switches = NAN;
  };
  std::vector<Share> shares;
  double PerMillion(uint64_t n) const {
    return periods ? 1e6 * static_cast<double>(n) / static_cast<double>(periods) : NAN;
  }
  // Late wake-ups per million wake-ups (a rate loop wakes a few more times than the stage ticks:
  // it runs until every process has stopped).
  double MissedWakeupsPerMillion() const {
    return lateness.n ? 1e6 * static_cast<double>(missed_wakeups) / static_cast<double>(lateness.n)
                      : NAN;
  }
};

nlohmann::json ToJson(const Quantiles& q) {
  return {{"n", q.n},
          {"p50_us", q.p50_us},
          {"p99_us", q.p99_us},
          {"p999_us", q.p999_us},
          {"max_us", q.max_us}};
}

nlohmann::json ToJson(const RunFigures& f) {
  nlohmann::json j = {
      {"path", f.path},
      {"periods", f.periods},
      {"missed_wakeups", f.missed_wakeups},
      {"missed_wakeups_per_million", FiniteOrNull(f.MissedWakeupsPerMillion())},
      {"lateness", ToJson(f.lateness)},
      {"failure", f.failure.empty() ? nlohmann::json() : nlohmann::json(f.failure)}};
  if (f.has_deadlines) {
    j["deadline_misses"] = f.deadline_misses;
    j["deadline_misses_per_million"] = FiniteOrNull(f.PerMillion(f.deadline_misses));
    j["encoder_to_drive"] = ToJson(f.encoder_to_drive);
    j["cpu_us_per_sample"] = FiniteOrNull(f.cpu_us_per_sample);
  }
  if (std::isfinite(f.cpu_us_per_sample_whole))
    j["cpu_us_per_sample_with_startup"] = f.cpu_us_per_sample_whole;
  if (!f.shares.empty()) {
    nlohmann::json shares = nlohmann::json::array();
    for (const RunFigures::Share& t : f.shares) {
      nlohmann::json one = {{"process", t.process}, {"cpu_us_per_sample", FiniteOrNull(t.cpu_us)}};
      if (!t.thread.empty())
        one["thread"] = t.thread, one["switches_per_sample"] = FiniteOrNull(t.switches);
      shares.push_back(one);
    }
    j["cpu_by_thread"] = shares;
  }
  return j;
}

Quantiles FromJson(const nlohmann::json& j) {
  Quantiles q;
  q.n = j.value("n", 0ull);
  q.p50_us = j.value("p50_us", 0.0), q.p99_us = j.value("p99_us", 0.0);
  q.p999_us = j.value("p999_us", 0.0), q.max_us = j.value("max_us", 0.0);
  return q;
}

// The first line of log holding `key` (and, when given, `also`), from just after key; "" if none.
std::string After(const std::string& log, const std::string& key, const std::string& also = "") {
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    const size_t at = line.find(key);
    if (at != std::string::npos && (also.empty() || line.find(also) != std::string::npos))
      return line.substr(at + key.size());
  }
  return {};
}

// What the deployment's processes logged as they stopped (runtime/host.cpp, plant_emulator,
// devices/stage_output): the rate loop at the sample rate, the stage's deadline misses, the
// encoder-to-drive latency.
void ReadProcessLog(const std::string& log, double rate_hz, RunFigures& f) {
  // "rate loop at 4000 Hz: 78 periods late by more than a period; lateness of the wake-ups n ..."
  const std::string loop = After(log, "rate loop at " + FormatNumber(rate_hz) + " Hz: ");
  unsigned long long missed = 0;
  const size_t summary = loop.find("wake-ups ");
  if (std::sscanf(loop.c_str(), "%llu periods late", &missed) == 1 &&
      summary != std::string::npos &&
      runtime::LatencyHistogram::ParseSummary(loop.c_str() + summary + 9, f.lateness)) {
    f.missed_wakeups = missed;
    f.periods = f.lateness.n;
  }
  // "11999 ticks at a latency budget of 2 samples: 118 deadline misses (...)"
  const std::string stage = After(log, "plant_emulator: ", "ticks at a latency budget");
  unsigned long long ticks = 0, misses = 0, budget = 0;
  if (std::sscanf(stage.c_str(), "%llu ticks at a latency budget of %llu samples: %llu deadline",
                  &ticks, &budget, &misses) == 3)
    f.periods = ticks, f.deadline_misses = misses;
  const std::string e2d =
      After(log, "encoder-to-drive latency (counts published -> drive command here) ");
  runtime::LatencyHistogram::ParseSummary(e2d.c_str(), f.encoder_to_drive);
  f.measured = f.lateness.n > 0 && ticks > 0;
}

fs::path TempFolder() {
  std::string pattern = (fs::temp_directory_path() / "crest-bench-realtime-XXXXXX").string();
  if (!mkdtemp(pattern.data())) throw std::runtime_error("cannot make a folder in /tmp");
  return pattern;
}

RunFigures RunCrest(const RealtimeBenchOptions& o, double rate, const std::string& bus,
                    int domain) {
  RunFigures f;
  f.path = bus;
  const fs::path dir = TempFolder();
  std::string out, err;
  const int status = runtime::RunCapture(
      {runtime::SelfExecutable().string(), "launch", o.deploy, "--rate-hz", FormatNumber(rate),
       "--bus", bus, "--domain", std::to_string(domain), "--duration-s", FormatNumber(o.seconds),
       "--run-dir", dir.string(), "--force", "--json"},
      &out, &err);
  std::error_code ec;
  fs::remove_all(dir, ec);
  const nlohmann::json j = nlohmann::json::parse(out, nullptr, false);
  if (!j.is_object()) {
    // Refused before it ran (exit 2: a bad rate, an uncertified controller): nothing to measure.
    const std::string reason = After(err, "crest launch: ");
    throw InvalidSpec("crest launch " + o.deploy + " at " + FormatNumber(rate) + " Hz on " + bus +
                      " did not run (exit " + std::to_string(status) + ")" +
                      (reason.empty() ? "" : ": " + reason));
  }
  if (!j.value("ok", false))
    f.failure = j["failure"].is_string() ? j["failure"].get<std::string>() : "failed";
  if (j["running_cpu_us_per_sample"].is_number())
    f.cpu_us_per_sample = j["running_cpu_us_per_sample"].get<double>();
  if (j["cpu_us_per_sample"].is_number())
    f.cpu_us_per_sample_whole = j["cpu_us_per_sample"].get<double>();
  if (j["running_cpu_by_thread"].is_object())
    for (const nlohmann::json& t : j["running_cpu_by_thread"]["threads"])
      f.shares.push_back({t.value("process", ""), t.value("thread", ""),
                          t.value("cpu_us_per_sample", NAN), t.value("switches_per_sample", NAN)});
  ReadProcessLog(err, rate, f);
  if (!f.measured && f.failure.empty())
    f.failure = "its processes logged no rate loop at " + FormatNumber(rate) + " Hz or no stage";
  return f;
}

RunFigures RunFloor(const RealtimeBenchOptions& o, double rate, const runtime::DeploySpec& spec) {
  RunFigures f;
  f.path = "udp floor";
  std::string out, err;
  const int status = runtime::RunCapture(
      {FloorExecutable().string(), "--rate-hz", FormatNumber(rate), "--seconds",
       FormatNumber(o.seconds), "--budget", std::to_string(spec.latency_budget_samples),
       "--priority", std::to_string(spec.realtime.priority), "--processes", FloorProcesses(spec)},
      &out, &err);
  const nlohmann::json j = nlohmann::json::parse(out, nullptr, false);
  if (status != 0 || !j.is_object()) {
    f.failure = "crest-udp-floor failed (exit " + std::to_string(status) + "): " + err;
    return f;
  }
  f.measured = true;
  f.periods = j.value("periods", 0ull);
  f.missed_wakeups = j.value("missed_wakeups", 0ull);
  f.deadline_misses = j.value("deadline_misses", 0ull);
  f.lateness = FromJson(j["lateness"]);
  f.encoder_to_drive = FromJson(j["encoder_to_drive"]);
  f.cpu_us_per_sample = j.value("cpu_us_per_sample", NAN);
  // Each of the floor's processes, in the deployment's order (the JSON object's is alphabetical).
  const nlohmann::json& per_process = j["cpu_s_per_process"];
  std::istringstream names(FloorProcesses(spec));
  for (std::string process; f.periods > 0 && std::getline(names, process, ',');)
    if (per_process.contains(process) && per_process[process].is_number())
      f.shares.push_back({process, "",
                          1e6 * per_process[process].get<double>() / static_cast<double>(f.periods),
                          NAN});
  return f;
}

fs::path OnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && access((fs::path(d) / name).c_str(), X_OK) == 0) return fs::path(d) / name;
  return {};
}

// cyclictest's histogram (-h: one line "latency_us count" per microsecond, then "# Total:",
// "# Max Latencies:", "# Histogram Overflows:") as quantiles and the wake-ups late by more than
// a period.
RunFigures ReadCyclictest(const std::string& out, double period_us) {
  RunFigures f;
  f.path = "cyclictest";
  f.has_deadlines = false;
  std::vector<std::pair<unsigned long, unsigned long long>> bins;
  unsigned long long overflows = 0, max_us = 0;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    unsigned long us = 0;
    unsigned long long n = 0;
    if (line[0] != '#' && std::sscanf(line.c_str(), "%lu %llu", &us, &n) == 2) {
      if (n) bins.emplace_back(us, n);
    } else {
      std::sscanf(line.c_str(), "# Max Latencies: %llu", &max_us);
      std::sscanf(line.c_str(), "# Histogram Overflows: %llu", &overflows);
    }
  }
  unsigned long long total = overflows;
  for (const auto& [us, n] : bins) total += n;
  if (total == 0) {
    f.failure = "cyclictest printed no histogram";
    return f;
  }
  const auto quantile = [&](double q) {
    const double target = q * static_cast<double>(total);
    unsigned long long seen = 0;
    for (const auto& [us, n] : bins)
      if (static_cast<double>(seen += n) >= target) return static_cast<double>(us);
    return static_cast<double>(max_us);  // in the overflow
  };
  f.measured = true;
  f.periods = total;
  f.lateness = {total, quantile(0.5), quantile(0.99), quantile(0.999), static_cast<double>(max_us)};
  f.missed_wakeups = overflows;
  for (const auto& [us, n] : bins)
    if (static_cast<double>(us) > period_us) f.missed_wakeups += n;
  return f;
}

fs::path CyclictestExecutable() {
  const fs::path exe = OnPath("cyclictest");
  if (exe.empty())
    throw InvalidSpec(
        "cyclictest is not installed (apt-get install rt-tests; --no-cyclictest "
        "runs without it)");
  return exe;
}

RunFigures RunCyclictest(const RealtimeBenchOptions& o, double rate, int priority) {
  const fs::path exe = CyclictestExecutable();
  // The rate loop's period in whole microseconds (cyclictest's -i), as crest's is at this rate;
  // --laptop: /dev/cpu_dma_latency left alone, as crest leaves it.
  const long period_us = std::lround(1e6 / rate);
  std::vector<std::string> argv{
      exe.string(), "--laptop",
      "-q",         "-m",
      "-t",         "1",
      "-i",         std::to_string(period_us),
      "-D",         std::to_string(static_cast<long>(std::ceil(o.seconds))),
      "-h",         "100000"};
  if (priority > 0)
    argv.insert(argv.end(), {"--policy=fifo", "-p", std::to_string(priority)});
  else
    argv.insert(argv.end(), {"--policy=other", "-p", "0"});
  std::string out, err;
  const int status = runtime::RunCapture(argv, &out, &err);
  RunFigures f = ReadCyclictest(out, static_cast<double>(period_us));
  if (status != 0) f.failure = "cyclictest exit " + std::to_string(status) + ": " + err;
  return f;
}

std::string Cell(double v, int decimals) {
  return std::isfinite(v) ? FormatFixed(v, decimals) : std::string("-");
}

std::string Ratio(double a, double b) {
  return std::isfinite(a) && std::isfinite(b) && b > 0.0 ? FormatFixed(a / b, 2) + "x" : "-";
}

// "emulator 62.3: rate loop 38.5 (1.48), recvUC 20.3 (1.00), main 3.3, others 0.2" a process, in
// us a sample (times scheduled in a sample) for the threads of 0.5 us a sample or more; the floor's
// "emulator 31.2, encoder 26.6, ...".
void PrintShares(RunFigures f) {
  if (f.shares.empty()) return;
  // The processes in the order they came, each one's threads the busiest first.
  std::vector<std::string> processes;
  for (const RunFigures::Share& t : f.shares)
    if (std::find(processes.begin(), processes.end(), t.process) == processes.end())
      processes.push_back(t.process);
  const auto rank = [&](const RunFigures::Share& t) {
    return std::find(processes.begin(), processes.end(), t.process) - processes.begin();
  };
  std::stable_sort(f.shares.begin(), f.shares.end(),
                   [&](const RunFigures::Share& a, const RunFigures::Share& b) {
                     return rank(a) != rank(b) ? rank(a) < rank(b) : a.cpu_us > b.cpu_us;
                   });
  std::string line;
  for (const std::string& p : processes) {
    double total = 0.0, others = 0.0;
    std::string threads;
    for (const RunFigures::Share& t : f.shares) {
      if (t.process != p) continue;
      total += t.cpu_us;
      if (t.thread.empty()) continue;
      if (t.cpu_us < 0.5) {
        others += t.cpu_us;
        continue;
      }
      threads += (threads.empty() ? "" : ", ") + t.thread + " " + Cell(t.cpu_us, 1) +
                 (t.switches >= 0.1 ? " (" + Cell(t.switches, 2) + ")" : "");
    }
    if (others > 0.0) threads += (threads.empty() ? "others " : ", others ") + Cell(others, 1);
    if (threads.empty()) {
      line += (line.empty() ? "" : ", ") + p + " " + Cell(total, 1);
    } else {
      std::printf("    %-11s %s %s: %s\n",
                  line.empty() && p == processes.front() ? f.path.c_str() : "", p.c_str(),
                  Cell(total, 1).c_str(), threads.c_str());
    }
  }
  if (!line.empty()) std::printf("    %-11s %s\n", f.path.c_str(), line.c_str());
}

int RunRealtimeBench(RealtimeBenchOptions o) {
  runtime::DeploySpec spec = runtime::LoadDeploy(o.deploy, components::CrestCatalog());
  if (spec.mode != transport::Mode::kRealtime)
    throw InvalidSpec(o.deploy +
                      ": mode is lockstep; crest bench realtime runs a realtime "
                      "deployment (crest bench lockstep measures a lockstep one)");
  if (o.rates.empty()) throw InvalidSpec("--rates: give at least one rate");
  for (const std::string& b : o.buses)
    if (b != "cyclonedds" && b != "fastdds")
      throw InvalidSpec("--buses " + b + " must be cyclonedds or fastdds");
  // Every rate as crest launch will check it (the controller designed and certified at it), before
  // any runs.
  for (const double r : o.rates) {
    components::LaunchArgs a;
    a.deploy = o.deploy;
    a.rate_hz = r;
    a.force = true;
    components::PrepareLaunch(a);
  }
  const int runs = static_cast<int>(o.rates.size() * o.buses.size());
  if (o.domain + runs - 1 > kMaxDomainId)
    throw InvalidSpec("--domain " + std::to_string(o.domain) + ": " + std::to_string(runs) +
                      " runs need domains up to " + std::to_string(o.domain + runs - 1) +
                      ", beyond " + std::to_string(kMaxDomainId));
  if (o.floor) FloorExecutable();  // both found before anything runs
  if (o.cyclictest) CyclictestExecutable();

  const int priority = spec.realtime.priority;
  const int watchdog_periods =
      spec.params.count("actuator_output")
          ? components::LoadActuatorParams(spec.params.at("actuator_output")).watchdog_periods
          : 0;
  nlohmann::json result = {{"deploy", o.deploy},
                           {"seconds", o.seconds},
                           {"latency_budget_samples", spec.latency_budget_samples},
                           {"priority", priority},
                           {"floor_processes", FloorProcesses(spec)},
                           {"load_average_before", LoadAverage()},
                           {"rates", nlohmann::json::array()}};
  std::map<std::string, double> highest_under_1pct;
  int domain = o.domain;
  if (!o.json)
    std::printf(
        "%s for %s s a run, latency budget %d samples, priority %d, floor processes %s, load "
        "average %s\n",
        o.deploy.c_str(), FormatNumber(o.seconds).c_str(), spec.latency_budget_samples, priority,
        FloorProcesses(spec).c_str(), LoadAverage().c_str());
  for (const double rate : o.rates) {
    std::vector<RunFigures> rows;
    for (const std::string& bus : o.buses) {
      if (!o.json) std::cerr << "measuring " << bus << " at " << rate << " Hz ..." << std::endl;
      rows.push_back(RunCrest(o, rate, bus, domain++));
    }
    const RunFigures floor = o.floor ? RunFloor(o, rate, spec) : RunFigures{};
    const RunFigures host = o.cyclictest ? RunCyclictest(o, rate, priority) : RunFigures{};
    if (o.floor) rows.push_back(floor);
    nlohmann::json at = {
        {"rate_hz", rate}, {"load_average", LoadAverage()}, {"runs", nlohmann::json::array()}};
    for (const RunFigures& f : rows) {
      nlohmann::json j = ToJson(f);
      if (floor.measured && f.path != floor.path)
        j["cpu_ratio_to_floor"] = FiniteOrNull(f.cpu_us_per_sample / floor.cpu_us_per_sample);
      if (host.measured) {
        j["lateness_p50_ratio_to_cyclictest"] =
            FiniteOrNull(f.lateness.p50_us / host.lateness.p50_us);
        j["lateness_p99_ratio_to_cyclictest"] =
            FiniteOrNull(f.lateness.p99_us / host.lateness.p99_us);
        // The host's own missed wake-ups + 10 % (the composed.yaml target).
        j["deadline_misses_within_host_plus_10pct"] =
            f.PerMillion(f.deadline_misses) <= 1.1 * host.MissedWakeupsPerMillion();
      }
      if (f.measured && f.failure.empty() && f.PerMillion(f.deadline_misses) < 1e4)
        highest_under_1pct[f.path] = std::max(highest_under_1pct[f.path], rate);
      at["runs"].push_back(j);
    }
    if (host.measured || !host.failure.empty()) at["cyclictest"] = ToJson(host);
    // What the deployment's timing needs on this host, from each bus's tail, kept for crest launch.
    std::vector<runtime::TimingNeed> needs;
    for (size_t i = 0; i < o.buses.size(); ++i) {
      const RunFigures& f = rows[i];
      if (!f.measured || !f.failure.empty()) continue;
      runtime::TimingNeed need =
          runtime::TimingNeedOf(rate, f.lateness.p999_us, f.lateness.max_us,
                                f.encoder_to_drive.p999_us, f.encoder_to_drive.max_us, o.seconds);
      need.bus = f.path;
      runtime::SaveTimingNeed(spec.name, rate, need);
      at["runs"][i]["timing_need"] = {{"latency_budget_samples", need.latency_budget_samples},
                                      {"deadline_periods", need.deadline_periods},
                                      {"watchdog_periods", need.deadline_periods},
                                      {"stall_us", need.stall_us}};
      needs.push_back(need);
    }
    result["rates"].push_back(at);
    if (o.json) continue;
    std::printf("\n%s Hz (load average %s)\n", FormatNumber(rate).c_str(), LoadAverage().c_str());
    std::printf("  %-11s %12s %8s %11s %11s %22s %12s %20s\n", "path", "CPU us/smp", "x floor",
                "misses /M", "late wk /M", "wake-up p50/p99/max us", "x cyclictest",
                "enc->drive p50/p99 us");
    const auto print = [&](const RunFigures& f) {
      const std::string wake = Cell(f.lateness.p50_us, 1) + "/" + Cell(f.lateness.p99_us, 1) + "/" +
                               Cell(f.lateness.max_us, 0);
      const std::string e2d = f.has_deadlines ? Cell(f.encoder_to_drive.p50_us, 1) + "/" +
                                                    Cell(f.encoder_to_drive.p99_us, 1)
                                              : "-";
      const std::string x_host = host.measured && f.path != host.path
                                     ? Ratio(f.lateness.p50_us, host.lateness.p50_us) + "/" +
                                           Ratio(f.lateness.p99_us, host.lateness.p99_us)
                                     : "-";
      std::printf("  %-11s %12s %8s %11s %11s %22s %12s %20s%s\n", f.path.c_str(),
                  f.has_deadlines ? Cell(f.cpu_us_per_sample, 2).c_str() : "-",
                  floor.measured && f.has_deadlines && f.path != floor.path
                      ? Ratio(f.cpu_us_per_sample, floor.cpu_us_per_sample).c_str()
                      : "-",
                  f.has_deadlines ? Cell(f.PerMillion(f.deadline_misses), 0).c_str() : "-",
                  Cell(f.MissedWakeupsPerMillion(), 0).c_str(), wake.c_str(), x_host.c_str(),
                  e2d.c_str(), f.failure.empty() ? "" : ("  (" + f.failure + ")").c_str());
    };
    for (const RunFigures& f : rows) print(f);
    if (host.measured || !host.failure.empty()) print(host);
    std::printf(
        "  where the CPU goes while running, us a sample (a thread's times scheduled in, a "
        "sample):\n");
    for (const RunFigures& f : rows) PrintShares(f);
    for (const runtime::TimingNeed& n : needs)
      std::printf(
          "  this host needs, on %s: latency_budget_samples >= %d, deadline_periods and the "
          "actuator's watchdog_periods >= %d (longest stall %.2f ms in %s s); the deployment has "
          "%d, %d and %d\n",
          n.bus.c_str(), n.latency_budget_samples, n.deadline_periods, n.stall_us / 1e3,
          FormatNumber(n.seconds).c_str(), spec.latency_budget_samples, spec.deadline_periods,
          watchdog_periods);
  }
  nlohmann::json highest = nlohmann::json::object();
  for (const auto& [path, rate] : highest_under_1pct) highest[path] = rate;
  result["highest_rate_under_1pct_deadline_misses"] = highest;
  result["load_average_after"] = LoadAverage();
  if (o.json) {
    std::cout << result.dump(2) << "\n";
    return kOk;
  }
  std::printf("\nhighest rate with under 1 %% deadline misses, of those run:");
  for (const auto& [path, rate] : highest_under_1pct)
    std::printf("  %s %s Hz", path.c_str(), FormatNumber(rate).c_str());
  std::printf("%s\n", highest_under_1pct.empty() ? " none" : "");
  std::printf(
      "the needs are kept in %s for crest launch, which warns when a deployment's are "
      "shorter\n",
      runtime::HostTimingFile().c_str());
  std::printf(
      "targets: CPU per sample within 1.5x of the floor's; wake-up lateness p50 and p99 within "
      "1.5x of cyclictest's; deadline misses per million within the host's missed wake-ups "
      "(cyclictest's 'late wk /M') + 10 %%\n");
  return kOk;
}

}  // namespace

void AddBenchRealtimeCommand(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<RealtimeBenchOptions>();
  CLI::App* cmd = bench.add_subcommand(
      "realtime",
      "A realtime deployment at several rates beside its raw-UDP floor loop and cyclictest");
  cmd->add_option("deploy", o->deploy,
                  "a realtime deploy file (default deploy/local-realtime.yaml)");
  cmd->add_option("--rates", o->rates, "sample rates, Hz")
      ->delimiter(',')
      ->check(Positive(kMaxSampleRateHz));
  cmd->add_option("--buses", o->buses, "cyclonedds, fastdds (one run of each per rate)")
      ->delimiter(',');
  cmd->add_option("--seconds", o->seconds, "length of each run")->check(Positive(3600));
  cmd->add_flag("!--no-floor", o->floor, "without the raw-UDP floor loop");
  cmd->add_flag("!--no-cyclictest", o->cyclictest, "without cyclictest");
  cmd->add_option("--domain", o->domain, "first DDS domain id (one per run)")
      ->check(Within(0, kMaxDomainId));
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->callback([o, exit_code] {
    *exit_code = Guard("bench realtime", [&] { return RunRealtimeBench(*o); });
  });
}

}  // namespace crest::cli
