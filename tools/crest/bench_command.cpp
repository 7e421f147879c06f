// crest bench transport [--backends ...] [--samples N] [--payload position|loop_signals] [--json]
//
// Ping-pong latency over each bus backend and over a raw UDP socket (the floor), same payloads
// (crest::experiments, pingpong.hpp, measures; this prints). The echo side of each network path is
// `crest bench echo`, a process of its own. DDS paths use the realtime samples QoS (best effort,
// keep last 1) unless --qos lockstep; one DDS domain per path from --domain up.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "crest/cli.hpp"
#include "experiments/pingpong.hpp"
#include "runtime/supervisor.hpp"

namespace crest::cli {
namespace {

struct BenchCommand {
  experiments::PingPongOptions run;
  std::vector<std::string> backends{"udp",     "ddsperf",    "memory",
                                    "fastdds", "cyclonedds", "fastdds-cyclonedds"};
  int domain = 200;
  bool json = false;
  bool secure = false;  // Cyclone DDS and Fast DDS unsecured, +sign and +encrypt
};

int RunBench(BenchCommand& c) {
  c.run.echo_command = {runtime::SelfExecutable().string(), "bench", "echo"};
  if (c.secure) {
    // The same vendors unsecured, signed and encrypted, in this run.
    c.backends = {"cyclonedds", "cyclonedds+sign", "cyclonedds+encrypt",
                  "fastdds",    "fastdds+sign",    "fastdds+encrypt"};
    // A fresh private folder (mkdtemp: 0700, a name no one could have prepared).
    std::string pattern =
        (std::filesystem::temp_directory_path() / "crest-bench-security-XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw InvalidSpec("--secure: cannot make a temporary folder");
    const std::filesystem::path dir = pattern;
    experiments::MakeBenchSecurity(dir.string(), c.domain,
                                   c.domain + static_cast<int>(c.backends.size()));
    c.run.security_dir = dir.string();
  }
  struct Cleanup {
    std::string dir;
    ~Cleanup() {
      std::error_code ec;
      if (!dir.empty()) std::filesystem::remove_all(dir, ec);
    }
  } cleanup{c.run.security_dir};
  experiments::CheckPingPong(c.run, c.backends);
  std::vector<std::pair<std::string, experiments::LatencyStats>> results;
  int domain = c.domain;
  for (const auto& b : c.backends) {
    if (!c.json) std::cerr << "measuring " << b << " ..." << std::endl;
    results.emplace_back(b, experiments::MeasurePath(c.run, b, domain++));
  }
  // Every path against both floors of this run: the raw socket and Cyclone's own tool.
  const experiments::LatencyStats *udp = nullptr, *ddsperf = nullptr;
  for (const auto& [name, s] : results) {
    if (name == "udp") udp = &s;
    if (name == "ddsperf") ddsperf = &s;
  }
  nlohmann::json j = {{"payload", c.run.payload},
                      {"samples", c.run.samples},
                      {"unit", "us one-hop (half round trip)"},
                      {"load_average", LoadAverage()},
                      {"results", nlohmann::json::array()}};
  if (!c.json) {
    std::printf("one-hop latency (half round trip), %s payload, %d samples, %s, load average %s\n",
                c.run.payload.c_str(), c.run.samples,
                c.run.shared_memory ? "Fast DDS shared memory on" : "UDP only",
                LoadAverage().c_str());
    std::printf("%-20s %10s %10s %10s %10s %6s   %-16s %s\n", "path", "median us", "p99 us",
                "p99.9 us", "max us", "lost", "x UDP (p50, p99)", "x ddsperf (p50, p99)");
  }
  for (const auto& [name, s] : results) {
    nlohmann::json r = {{"path", name},
                        {"median_us", s.median_us},
                        {"p99_us", s.p99_us},
                        {"p999_us", FiniteOrNull(s.p999_us)},
                        {"max_us", s.max_us},
                        {"lost", s.lost < 0 ? nlohmann::json() : nlohmann::json(s.lost)},
                        {"round_trips", s.samples > 0 ? s.samples : c.run.samples}};
    if (s.lost > 0) {
      r["lost_at"] = s.lost_at;
      r["lost_in_warmup"] = s.lost_in_warmup;
    }
    for (const auto& [floor, key] : {std::pair{udp, "udp"}, std::pair{ddsperf, "ddsperf"}}) {
      if (!floor) continue;
      r[std::string("ratio_median_") + key] = s.median_us / floor->median_us;
      r[std::string("ratio_p99_") + key] = s.p99_us / floor->p99_us;
      r[std::string("ratio_p999_") + key] = FiniteOrNull(s.p999_us / floor->p999_us);
      r[std::string("ratio_max_") + key] = s.max_us / floor->max_us;
    }
    j["results"].push_back(r);
    if (c.json) continue;
    auto cell = [](double v, const char* format) {
      char buf[32];
      if (!std::isfinite(v)) return std::string("-");
      std::snprintf(buf, sizeof buf, format, v);
      return std::string(buf);
    };
    std::printf("%-20s %10.2f %10.2f %10s %10.1f %6s", name.c_str(), s.median_us, s.p99_us,
                cell(s.p999_us, "%.2f").c_str(), s.max_us,
                s.lost < 0 ? "-" : std::to_string(s.lost).c_str());
    for (const experiments::LatencyStats* floor : {udp, ddsperf})
      std::printf("   %-16s", floor ? (cell(s.median_us / floor->median_us, "%.2fx") + ", " +
                                       cell(s.p99_us / floor->p99_us, "%.2fx"))
                                          .c_str()
                                    : "-");
    if (s.lost > 0) {
      std::string at;
      for (const int i : s.lost_at) at += (at.empty() ? "" : ",") + std::to_string(i);
      std::printf("   lost round trips %s of %d (%d in the warm-up of %d)", at.c_str(),
                  c.run.warmup + c.run.samples, s.lost_in_warmup, c.run.warmup);
    }
    std::printf("\n");
  }
  if (!c.json && ddsperf)
    std::printf(
        "ddsperf prints a median and p99 per second (weighted by count here) and counts no "
        "lost round trips: its p99.9 and lost are '-'\n");
  if (c.json) std::cout << j.dump(2) << "\n";
  return kOk;
}

}  // namespace

void AddBenchCommand(CLI::App& app, int* exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks");
  bench->require_subcommand(1);
  auto c = std::make_shared<BenchCommand>();
  CLI::App* transport =
      bench->add_subcommand("transport", "Ping-pong latency per bus backend against raw UDP");
  transport
      ->add_option("--backends", c->backends,
                   "paths: udp, ddsperf, memory, fastdds, cyclonedds, fastdds-cyclonedds, "
                   "cyclonedds-fastdds")
      ->delimiter(',');
  transport->add_option("--samples", c->run.samples, "round trips measured (after warm-up)")
      ->check(Within(100, 1e7));
  transport->add_option("--warmup", c->run.warmup, "round trips discarded first")
      ->check(Within(0, 1e6));
  transport->add_option("--payload", c->run.payload, "position (small) or loop_signals (4 kB)");
  transport->add_option("--domain", c->domain, "first DDS domain id (one per path)")
      ->check(Within(0, kMaxDomainId - 6));
  transport->add_flag("!--no-shm", c->run.shared_memory,
                      "Fast DDS over UDP only (no shared memory)");
  transport->add_option("--qos", c->run.qos, "samples QoS class: realtime (default) or lockstep");
  transport->add_option("--peer", c->run.peer,
                        "across hosts: the far host's address, where `crest bench echo --backend B "
                        "--peer <this host>` runs (one path a run: udp, fastdds or cyclonedds)");
  transport->add_option("--interface", c->run.interface,
                        "with --peer: this host's address toward it (default: the routed one)");
  transport->add_option("--udp-port", c->run.udp_port, "with --peer: the udp echo's port there")
      ->check(Within(1, 65535));
  transport->add_flag("--json", c->json, "print JSON");
  transport->add_flag(
      "--secure", c->secure,
      "DDS-Security cost: Cyclone DDS and Fast DDS unsecured, signed and encrypted, "
      "in one run (replaces --backends)");
  transport->callback(
      [c, exit_code] { *exit_code = Guard("bench transport", [&] { return RunBench(*c); }); });

  auto e = std::make_shared<experiments::EchoOptions>();
  CLI::App* echo = bench->add_subcommand(
      "echo",
      "The echo side of crest bench transport; on a far host with --peer: crest bench echo "
      "--backend cyclonedds --peer <measuring host> (until Ctrl-C)");
  echo->add_option("--backend", e->backend, "udp, fastdds or cyclonedds")->required();
  echo->add_option("--peer", e->peer, "the measuring host's address (none: loopback)");
  echo->add_option("--interface", e->interface,
                   "with --peer: this host's address toward it (default: the routed one)");
  echo->add_option("--payload", e->payload);
  echo->add_option("--domain", e->domain)->check(Within(0, kMaxDomainId));
  echo->add_option("--udp-port", e->udp_port, "udp: the port to answer on (--peer: 7399)")
      ->check(Within(0, 65535));
  echo->add_flag("--shm,!--no-shm", e->shared_memory);
  echo->add_option("--qos", e->qos);
  echo->add_option("--security", e->security_dir);
  echo->add_option("--protection", e->protection);
  echo->callback([e, exit_code] {
    *exit_code = Guard("bench echo", [&] { return experiments::RunEcho(*e); });
  });
  AddBenchLockstepCommand(*bench, exit_code);
  AddBenchRealtimeCommand(*bench, exit_code);
}

}  // namespace crest::cli
