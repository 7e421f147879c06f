// crest bench transport [--backends ...] [--samples N] [--payload position|loop_signals] [--json]
//
// Ping-pong latency over each bus backend and over a raw UDP socket (the floor), same payloads.
// One-hop latency is half the round trip, from Write to the data arriving in the reader's
// listener (the echo answers from its listener, as ddsperf does; a thread hop to a waiting
// application thread would add a scheduler wake-up per hop). The echo side of every network path
// runs in a separate process (crest bench echo, started here); the memory backend is measured the
// way crest composes components: writer and reader stepping in one thread. DDS paths use the
// realtime samples QoS (best effort, keep last 1), lost round trips are counted.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/errors.hpp"
#include "crest/cli.hpp"
#include "runtime/supervisor.hpp"
#include "transport/bus.hpp"

namespace crest::cli {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace tr = crest::transport;
namespace msg = crest::messages;

struct BenchOptions {
  std::vector<std::string> backends{"udp", "memory", "fastdds", "cyclonedds", "fastdds-cyclonedds"};
  int samples = 5000;
  int warmup = 500;
  std::string payload = "position";
  int domain = 200;
  bool json = false;
  bool shared_memory = true;
  std::string qos = "realtime";
};

struct EchoOptions {
  std::string backend;
  std::string payload = "position";
  int domain = 200;
  int udp_port = 0;
  bool shared_memory = true;
  std::string qos = "realtime";
};

volatile sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

// qos: "realtime" (the realtime samples class: best effort, keep last 1, deadline watchdog) or
// "lockstep" (reliable, bounded keep all, no deadline).
tr::BusOptions BenchBus(const std::string& backend, int domain, bool shared_memory,
                        const std::string& qos) {
  tr::BusOptions o;
  o.backend = backend;
  o.domain_id = domain;
  o.mode = qos == "lockstep" ? tr::Mode::kLockstep : tr::Mode::kRealtime;
  o.sample_rate_hz = 1.0;  // the deadline watchdog of 4 periods out of the way (4 s)
  o.participant_name = "crest-bench";
  o.network.interface = "127.0.0.1";
  o.network.peers = {"127.0.0.1"};
  o.network.multicast = false;
  o.network.shared_memory = shared_memory;
  return o;
}

struct Stats {
  double median, p99, p999, max;
  int lost;
};

Stats Summarize(std::vector<double> one_hop_us, int lost) {
  std::sort(one_hop_us.begin(), one_hop_us.end());
  auto q = [&](double f) {
    return one_hop_us[std::min(one_hop_us.size() - 1,
                               static_cast<size_t>(f * static_cast<double>(one_hop_us.size())))];
  };
  return {q(0.5), q(0.99), q(0.999), one_hop_us.back(), lost};
}

// The i-th payload; blocks of loop signals advance by their sample count, as the receiving side's
// sequence check expects.
template <typename T>
T Payload(uint64_t i) {
  T m{};
  m.k = i;
  if constexpr (std::is_same_v<T, msg::LoopSignals>) {
    m.k = i * msg::kLoopBlockSamples;
    m.count = msg::kLoopBlockSamples;
    for (int s = 0; s < msg::kLoopBlockSamples; ++s) m.y[s] = 1e-9 * s;
  }
  return m;
}

// The echo process: returns every ping as a pong until SIGTERM.
template <typename T>
int EchoBus(const EchoOptions& o) {
  auto bus = tr::Bus::Create(BenchBus(o.backend, o.domain, o.shared_memory, o.qos));
  auto ping = bus->CreateSubscriber<T>("bench_ping");
  auto pong = bus->CreatePublisher<T>("bench_pong");
  T m{};
  // Answer from the middleware's receive thread.
  ping.SetDataCallback([&] {
    while (ping.Take(m) == tr::ReadStatus::kNew) pong.Write(m);
  });
  while (!g_stop) std::this_thread::sleep_for(50ms);
  ping.SetDataCallback({});
  return kOk;
}

int EchoUdp(const EchoOptions& o) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(o.udp_port));
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return kFailure;
  timeval tv{0, 100000};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::vector<char> buf(65536);
  while (!g_stop) {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n =
        recvfrom(fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n > 0)
      sendto(fd, buf.data(), static_cast<size_t>(n), 0, reinterpret_cast<sockaddr*>(&from), len);
  }
  close(fd);
  return kOk;
}

int RunEcho(const EchoOptions& o) {
  signal(SIGTERM, OnSignal);
  signal(SIGINT, OnSignal);
  if (o.backend == "udp") return EchoUdp(o);
  return o.payload == "loop_signals" ? EchoBus<msg::LoopSignals>(o) : EchoBus<msg::Position>(o);
}

// Starts `crest bench echo ...` and returns its pid.
// `crest bench echo ...` as a child of its own; the echo stops (SIGTERM) when this goes out of
// scope.
class Echo {
 public:
  explicit Echo(const std::vector<std::string>& args) {
    std::vector<std::string> argv{runtime::SelfExecutable().string()};
    argv.insert(argv.end(), args.begin(), args.end());
    child_.Start("echo", argv);
  }
  ~Echo() { child_.StopAll(std::chrono::seconds(5)); }

 private:
  runtime::ProcessSupervisor child_;
};

int FreeUdpPort() {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

template <typename T>
Stats PingUdp(const BenchOptions& o) {
  const int port = FreeUdpPort();
  const Echo echo({"bench", "echo", "--backend", "udp", "--udp-port", std::to_string(port)});
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(static_cast<uint16_t>(port));
  timeval tv{0, 200000};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  T out = Payload<T>(0), in{};
  // Wait for the echo to bind (raw UDP: no sequence check, the index only pairs ping and pong).
  for (int i = 0; i < 100; ++i) {
    sendto(fd, &out, sizeof out, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
    if (recv(fd, &in, sizeof in, 0) > 0) break;
  }
  std::vector<double> hops;
  int lost = 0;
  for (int i = 0; i < o.warmup + o.samples; ++i) {
    out.k = static_cast<uint64_t>(i) + 1;
    const auto t0 = Clock::now();
    sendto(fd, &out, sizeof out, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
    bool ok = false;
    while (recv(fd, &in, sizeof in, 0) > 0) {
      if (in.k == out.k) {
        ok = true;
        break;
      }
    }
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    if (!ok) {
      ++lost;
      continue;
    }
    if (i >= o.warmup) hops.push_back(us / 2.0);
  }
  close(fd);
  return Summarize(hops, lost);
}

template <typename T>
Stats PingBus(const BenchOptions& o, const std::string& local, const std::string& remote,
              int domain) {
  const Echo echo({"bench", "echo", "--backend", remote, "--payload", o.payload, "--domain",
                   std::to_string(domain), o.shared_memory ? "--shm" : "--no-shm", "--qos", o.qos});
  auto bus = tr::Bus::Create(BenchBus(local, domain, o.shared_memory, o.qos));
  auto ping = bus->CreatePublisher<T>("bench_ping");
  auto pong = bus->CreateSubscriber<T>("bench_pong");
  const auto until = Clock::now() + 20s;
  while (Clock::now() < until && (ping.matched_readers() == 0 || pong.matched_writers() == 0))
    std::this_thread::sleep_for(10ms);
  if (ping.matched_readers() == 0 || pong.matched_writers() == 0) {
    throw std::runtime_error("bench: the " + remote + " echo never matched the " + local + " side");
  }
  std::this_thread::sleep_for(200ms);  // let discovery settle on both ends
  // The pong is timestamped on arrival in the receive thread; the main thread only paces.
  std::mutex mutex;
  std::condition_variable arrived;
  uint64_t expected = 0;
  Clock::time_point arrival{};
  bool got = false;
  T in{};
  pong.SetDataCallback([&] {
    while (pong.Take(in) == tr::ReadStatus::kNew) {
      const auto now = Clock::now();
      std::lock_guard<std::mutex> lock(mutex);
      if (in.k == expected) {
        arrival = now;
        got = true;
        arrived.notify_one();
      }
    }
  });
  std::vector<double> hops;
  int lost = 0, lost_in_a_row = 0;
  for (int i = 0; i < o.warmup + o.samples; ++i) {
    const T out = Payload<T>(static_cast<uint64_t>(i) + 1);
    std::unique_lock<std::mutex> lock(mutex);
    expected = out.k;
    got = false;
    const auto t0 = Clock::now();
    lock.unlock();
    ping.Write(out);
    lock.lock();
    if (!arrived.wait_for(lock, 200ms, [&] { return got; })) {
      ++lost;
      if (++lost_in_a_row == 20) {
        lock.unlock();
        pong.SetDataCallback({});
        throw std::runtime_error("bench: " + local + " -> " + remote +
                                 " lost 20 round trips in a row after " + std::to_string(i) +
                                 "; the echo stopped answering");
      }
      continue;
    }
    lost_in_a_row = 0;
    const double us = std::chrono::duration<double, std::micro>(arrival - t0).count();
    if (i >= o.warmup) hops.push_back(us / 2.0);
  }
  pong.SetDataCallback({});
  return Summarize(hops, lost);
}

// Composed components: the ping and the echo step in one thread over the memory bus.
template <typename T>
Stats PingMemory(const BenchOptions& o) {
  auto bus = tr::Bus::Create(BenchBus("memory", o.domain, false, o.qos));
  auto ping = bus->CreatePublisher<T>("bench_ping");
  auto ping_in = bus->CreateSubscriber<T>("bench_ping");
  auto pong = bus->CreatePublisher<T>("bench_pong");
  auto pong_in = bus->CreateSubscriber<T>("bench_pong");
  std::vector<double> hops;
  T mid{}, in{};
  for (int i = 0; i < o.warmup + o.samples; ++i) {
    const T out = Payload<T>(static_cast<uint64_t>(i) + 1);
    const auto t0 = Clock::now();
    ping.Write(out);
    ping_in.Take(mid);
    pong.Write(mid);
    pong_in.Take(in);
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    if (i >= o.warmup) hops.push_back(us / 2.0);
  }
  return Summarize(hops, 0);
}

template <typename T>
Stats Measure(const BenchOptions& o, const std::string& path, int domain) {
  if (path == "udp") return PingUdp<T>(o);
  if (path == "memory") return PingMemory<T>(o);
  const auto dash = path.find('-');
  if (dash == std::string::npos) return PingBus<T>(o, path, path, domain);
  return PingBus<T>(o, path.substr(0, dash), path.substr(dash + 1), domain);
}

int RunBench(const BenchOptions& o) {
  if (o.payload != "position" && o.payload != "loop_signals")
    throw InvalidSpec("--payload = " + o.payload + " must be position or loop_signals");
  if (o.samples < 100) throw InvalidSpec("--samples must be >= 100");
  if (o.qos != "realtime" && o.qos != "lockstep")
    throw InvalidSpec("--qos = " + o.qos + " must be realtime or lockstep");
  for (const auto& b : o.backends) {
    if (b != "udp" && b != "memory" && b != "fastdds" && b != "cyclonedds" &&
        b != "fastdds-cyclonedds" && b != "cyclonedds-fastdds")
      throw InvalidSpec(
          "--backends: '" + b +
          "' is not udp, memory, fastdds, cyclonedds, fastdds-cyclonedds or cyclonedds-fastdds");
  }
  std::vector<std::pair<std::string, Stats>> results;
  int domain = o.domain;
  for (const auto& b : o.backends) {
    if (!o.json) std::cerr << "measuring " << b << " ..." << std::endl;
    results.emplace_back(b, o.payload == "loop_signals" ? Measure<msg::LoopSignals>(o, b, domain)
                                                        : Measure<msg::Position>(o, b, domain));
    ++domain;
  }
  const Stats* floor = nullptr;
  for (const auto& [name, s] : results)
    if (name == "udp") floor = &s;
  nlohmann::json j = {{"payload", o.payload},
                      {"samples", o.samples},
                      {"unit", "us one-hop (half round trip)"},
                      {"results", nlohmann::json::array()}};
  if (!o.json) {
    std::printf("one-hop latency (half round trip), %s payload, %d samples, %s\n",
                o.payload.c_str(), o.samples,
                o.shared_memory ? "Fast DDS shared memory on" : "UDP only");
    std::printf("%-20s %10s %10s %10s %10s %6s   %s\n", "path", "median us", "p99 us", "p99.9 us",
                "max us", "lost", "ratio to UDP (median, p99)");
  }
  for (const auto& [name, s] : results) {
    nlohmann::json r = {{"path", name},      {"median_us", s.median}, {"p99_us", s.p99},
                        {"p999_us", s.p999}, {"max_us", s.max},       {"lost", s.lost}};
    if (floor) {
      r["ratio_median"] = s.median / floor->median;
      r["ratio_p99"] = s.p99 / floor->p99;
      r["ratio_p999"] = s.p999 / floor->p999;
      r["ratio_max"] = s.max / floor->max;
    }
    j["results"].push_back(r);
    if (!o.json) {
      std::printf("%-20s %10.2f %10.2f %10.2f %10.1f %6d", name.c_str(), s.median, s.p99, s.p999,
                  s.max, s.lost);
      if (floor) std::printf("   %.2fx, %.2fx", s.median / floor->median, s.p99 / floor->p99);
      std::printf("\n");
    }
  }
  if (o.json) std::cout << j.dump(2) << "\n";
  return kOk;
}

}  // namespace

void AddBenchCommand(CLI::App& app, int* exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks");
  bench->require_subcommand(1);
  auto o = std::make_shared<BenchOptions>();
  CLI::App* transport =
      bench->add_subcommand("transport", "Ping-pong latency per bus backend against raw UDP");
  transport
      ->add_option("--backends", o->backends,
                   "paths: udp, memory, fastdds, cyclonedds, fastdds-cyclonedds")
      ->delimiter(',');
  transport->add_option("--samples", o->samples, "round trips measured (after warm-up)");
  transport->add_option("--warmup", o->warmup, "round trips discarded first");
  transport->add_option("--payload", o->payload, "position (small) or loop_signals (4 kB)");
  transport->add_option("--domain", o->domain, "first DDS domain id (one per path)");
  transport->add_flag("!--no-shm", o->shared_memory, "Fast DDS over UDP only (no shared memory)");
  transport->add_option("--qos", o->qos, "samples QoS class: realtime (default) or lockstep");
  transport->add_flag("--json", o->json, "print JSON");
  transport->callback(
      [o, exit_code] { *exit_code = Guard("bench transport", [&] { return RunBench(*o); }); });

  auto e = std::make_shared<EchoOptions>();
  CLI::App* echo = bench->add_subcommand("echo", "(internal) echo side of crest bench transport");
  echo->group("");
  echo->add_option("--backend", e->backend)->required();
  echo->add_option("--payload", e->payload);
  echo->add_option("--domain", e->domain);
  echo->add_option("--udp-port", e->udp_port);
  echo->add_flag("--shm,!--no-shm", e->shared_memory);
  echo->add_option("--qos", e->qos);
  echo->callback([e, exit_code] { *exit_code = Guard("bench echo", [&] { return RunEcho(*e); }); });
  AddBenchLockstepCommand(*bench, exit_code);
}

}  // namespace crest::cli
