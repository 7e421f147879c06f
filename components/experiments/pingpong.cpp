#include "experiments/pingpong.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/errors.hpp"
#include "runtime/supervisor.hpp"
#include "security/security.hpp"
#include "transport/bus.hpp"

namespace crest::experiments {

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace tr = crest::transport;
namespace msg = crest::messages;

volatile sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

// qos: "realtime" (the realtime samples class: best effort, keep last 1, deadline watchdog) or
// "lockstep" (reliable, bounded keep all, no deadline). Loopback only.
// interface and peer: this end's address and the far host's (none: both ends on loopback).
tr::BusOptions BenchBus(const std::string& backend, int domain, bool shared_memory,
                        const std::string& qos, const std::string& security_dir = "",
                        const std::string& protection = "", const std::string& identity = "",
                        const std::string& interface = "", const std::string& peer = "") {
  tr::BusOptions o;
  o.backend = backend;
  o.domain_id = domain;
  o.mode = qos == "lockstep" ? tr::Mode::kLockstep : tr::Mode::kRealtime;
  o.sample_rate_hz = 1.0;  // the deadline watchdog of 4 periods out of the way (4 s)
  o.participant_name = "crest-bench";
  o.network.interface = peer.empty() ? "127.0.0.1" : interface;
  o.network.peers = {peer.empty() ? "127.0.0.1" : peer};
  o.network.multicast = false;
  o.network.shared_memory = shared_memory && peer.empty();
  if (!security_dir.empty()) {
    o.security = security::FilesOf(security_dir, identity, *security::ParseProtection(protection));
    security::CheckIdentity(*o.security, identity, domain);
  }
  return o;
}

// The round trips lost, by index (from the first of the warm-up).
struct Losses {
  int count = 0, in_warmup = 0;
  std::vector<int> at;
  void Add(int i, int warmup) {
    ++count;
    in_warmup += i < warmup ? 1 : 0;
    if (at.size() < 20) at.push_back(i);
  }
};

LatencyStats Summarize(std::vector<double> one_hop_us, const Losses& lost) {
  std::sort(one_hop_us.begin(), one_hop_us.end());
  auto q = [&](double f) {
    return one_hop_us[std::min(one_hop_us.size() - 1,
                               static_cast<size_t>(f * static_cast<double>(one_hop_us.size())))];
  };
  LatencyStats s;
  s.median_us = q(0.5), s.p99_us = q(0.99), s.p999_us = q(0.999), s.max_us = one_hop_us.back();
  s.lost = lost.count;
  s.lost_at = lost.at;
  s.lost_in_warmup = lost.in_warmup;
  return s;
}

// The i-th payload; blocks of loop signals advance by their sample count, as the receiving side's
// sequence check expects.
template <typename T>
uint64_t PayloadIndex(uint64_t i) {
  if constexpr (std::is_same_v<T, msg::LoopSignals>) return i * msg::kLoopBlockSamples;
  return i;
}
template <typename T>
T Payload(uint64_t i) {
  T m{};
  m.k = PayloadIndex<T>(i);
  if constexpr (std::is_same_v<T, msg::LoopSignals>) {
    m.count = msg::kLoopBlockSamples;
    for (int s = 0; s < msg::kLoopBlockSamples; ++s) m.y[s] = 1e-9 * s;
  }
  return m;
}

template <typename T>
int EchoBus(const EchoOptions& o) {
  auto bus =
      tr::Bus::Create(BenchBus(o.backend, o.domain, o.shared_memory, o.qos, o.security_dir,
                               o.protection, "echo", InterfaceFor(o.interface, o.peer), o.peer));
  auto ping = bus->CreateSubscriber<T>("bench_ping");
  auto pong = bus->CreatePublisher<T>("bench_pong");
  T m{};
  // Answer from the middleware's receive thread.
  ping.SetDataCallback([&] {
    while (ping.Take(m) == tr::ReadStatus::kNew) pong.Write(m);
  });
  while (!g_stop) std::this_thread::sleep_for(50ms);
  ping.SetDataCallback({});
  return 0;
}

sockaddr_in Loopback(int port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(port));
  return addr;
}

// address:port (an IPv4 address; InvalidSpec naming option otherwise).
sockaddr_in AddressOf(const std::string& address, int port, const std::string& option) {
  sockaddr_in addr = Loopback(port);
  if (inet_pton(AF_INET, address.c_str(), &addr.sin_addr) != 1)
    throw InvalidSpec(option + " = '" + address + "' is not an IPv4 address");
  return addr;
}

int EchoUdp(const EchoOptions& o) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr = o.peer.empty()
                         ? Loopback(o.udp_port)
                         : AddressOf(InterfaceFor(o.interface, o.peer), o.udp_port, "--interface");
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return 1;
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
  return 0;
}

// The echo as a child process; it stops (SIGTERM) when this goes out of scope.
class Echo {
 public:
  Echo(const PingPongOptions& o, const EchoOptions& echo) {
    if (o.echo_command.empty()) throw std::logic_error("ping-pong: no echo command");
    std::vector<std::string> argv = o.echo_command;
    for (std::string& a : EchoArguments(echo)) argv.push_back(std::move(a));
    child_.Start("echo", argv);
  }
  ~Echo() { child_.StopAll(std::chrono::seconds(5)); }

 private:
  runtime::ProcessSupervisor child_;
};

int FreeUdpPort() {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr = Loopback(0);
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

template <typename T>
LatencyStats PingUdp(const PingPongOptions& o) {
  EchoOptions e;
  e.backend = "udp", e.udp_port = o.peer.empty() ? FreeUdpPort() : o.udp_port;
  // With a peer the echo is `crest bench echo --peer` on the far host, started there.
  const std::optional<Echo> echo =
      o.peer.empty() ? std::optional<Echo>(std::in_place, o, e) : std::nullopt;
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  const sockaddr_in to =
      o.peer.empty() ? Loopback(e.udp_port) : AddressOf(o.peer, o.udp_port, "--peer");
  timeval tv{0, 200000};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  T out = Payload<T>(0), in{};
  // Wait for the echo to bind (raw UDP: no sequence check, the index only pairs ping and pong).
  for (int i = 0; i < 100; ++i) {
    sendto(fd, &out, sizeof out, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    if (recv(fd, &in, sizeof in, 0) > 0) break;
  }
  std::vector<double> hops;
  Losses lost;
  for (int i = 0; i < o.warmup + o.samples; ++i) {
    out.k = static_cast<uint64_t>(i) + 1;
    const auto t0 = Clock::now();
    sendto(fd, &out, sizeof out, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    bool ok = false;
    while (!ok && recv(fd, &in, sizeof in, 0) > 0) ok = in.k == out.k;
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    if (!ok) {
      lost.Add(i, o.warmup);
      continue;
    }
    if (i >= o.warmup) hops.push_back(us / 2.0);
  }
  close(fd);
  return Summarize(hops, lost);
}

// The ping-pong on the middleware's receive threads, as ddsperf's: each pong is timestamped in the
// reader's listener, which writes the next ping at once. The raw-UDP loop does the same on its one
// thread, so no path has a thread hand-off the others lack. The measuring thread only looks every
// 200 ms (it is woken once, at the end): a round trip still in flight since the last look is
// counted lost, and it writes the next ping itself.
template <typename T>
class PingLoop {
 public:
  PingLoop(tr::Publisher<T>& ping, tr::Subscriber<T>& pong, int round_trips, int warmup)
      : ping_(ping), pong_(pong), total_(round_trips), warmup_(warmup) {
    hops_.reserve(static_cast<size_t>(round_trips));
    pong_.SetDataCallback([this] {
      while (pong_.Take(in_) == tr::ReadStatus::kNew) {
        const auto now = Clock::now();
        std::lock_guard<std::mutex> lock(mutex_);
        if (next_ >= total_ || in_.k != out_.k) continue;  // late: its ping was counted lost
        if (next_ >= warmup_)
          hops_.push_back(std::chrono::duration<double, std::micro>(now - sent_).count() / 2.0);
        ++next_;
        WriteNext();
        if (next_ == total_) done_.notify_one();
      }
    });
  }
  ~PingLoop() { pong_.SetDataCallback({}); }

  // Runs every round trip; throws after 20 lost in a row (the echo has stopped).
  std::vector<double> Run(Losses& lost, const std::string& path) {
    std::unique_lock<std::mutex> lock(mutex_);
    WriteNext();
    int lost_in_a_row = 0;
    while (next_ < total_) {
      const int at = next_;
      if (done_.wait_for(lock, 200ms, [&] { return next_ == total_; }) || next_ != at) {
        lost_in_a_row = 0;
        continue;
      }
      lost.Add(at, warmup_);
      if (++lost_in_a_row == 20) {
        throw std::runtime_error("bench: " + path + " lost 20 round trips in a row after " +
                                 std::to_string(at) + "; the echo stopped answering");
      }
      ++next_;
      WriteNext();
    }
    return std::move(hops_);
  }

 private:
  // Under mutex_.
  void WriteNext() {
    if (next_ >= total_) return;
    out_.k = PayloadIndex<T>(static_cast<uint64_t>(next_) + 1);
    sent_ = Clock::now();
    ping_.Write(out_);
  }

  tr::Publisher<T>& ping_;
  tr::Subscriber<T>& pong_;
  const int total_, warmup_;
  std::mutex mutex_;
  std::condition_variable done_;
  int next_ = 0;  // the round trip in flight
  Clock::time_point sent_{};
  std::vector<double> hops_;
  T out_ = Payload<T>(1), in_{};
};

EchoOptions LocalEcho(const PingPongOptions& o, const std::string& backend, int domain,
                      const std::string& dir, const std::string& protection) {
  EchoOptions e;
  e.backend = backend, e.payload = o.payload, e.domain = domain, e.shared_memory = o.shared_memory;
  e.qos = o.qos, e.security_dir = dir, e.protection = protection;
  return e;
}

template <typename T>
LatencyStats PingBus(const PingPongOptions& o, const std::string& local, const std::string& remote,
                     int domain, const std::string& protection = "") {
  const std::string dir = protection.empty() ? "" : o.security_dir;
  // With a peer the echo is `crest bench echo --peer` on the far host, started there.
  const std::optional<Echo> echo =
      o.peer.empty()
          ? std::optional<Echo>(std::in_place, o, LocalEcho(o, remote, domain, dir, protection))
          : std::nullopt;
  auto bus = tr::Bus::Create(BenchBus(local, domain, o.shared_memory, o.qos, dir, protection,
                                      "ping", InterfaceFor(o.interface, o.peer), o.peer));
  auto ping = bus->CreatePublisher<T>("bench_ping");
  auto pong = bus->CreateSubscriber<T>("bench_pong");
  const auto until = Clock::now() + 20s;
  while (Clock::now() < until && (ping.matched_readers() == 0 || pong.matched_writers() == 0))
    std::this_thread::sleep_for(10ms);
  if (ping.matched_readers() == 0 || pong.matched_writers() == 0)
    throw std::runtime_error("bench: the " + remote + " echo never matched the " + local + " side" +
                             (o.peer.empty()
                                  ? std::string()
                                  : " (is `crest bench echo --backend " + remote +
                                        " --peer <this host> "
                                        "--domain " +
                                        std::to_string(domain) + "` running on " + o.peer + "?)"));
  std::this_thread::sleep_for(200ms);  // let discovery settle on both ends
  Losses lost;
  PingLoop<T> loop(ping, pong, o.warmup + o.samples, o.warmup);
  return Summarize(loop.Run(lost, local + " -> " + remote), lost);
}

// Composed components: the ping and the echo step in one thread over the memory bus.
template <typename T>
LatencyStats PingMemory(const PingPongOptions& o, int domain) {
  auto bus = tr::Bus::Create(BenchBus("memory", domain, false, o.qos));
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
  return Summarize(hops, Losses{});
}

// "14.452us" in microseconds (ddsperf prints ns, us, ms or s); NaN for anything else.
double DdsperfMicroseconds(const std::string& v) {
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  const std::string unit = end ? end : "";
  if (unit == "ns") return x * 1e-3;
  if (unit == "us") return x;
  if (unit == "ms") return x * 1e3;
  if (unit == "s") return x * 1e6;
  return std::numeric_limits<double>::quiet_NaN();
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

DdsperfStats ParseDdsperfPing(const std::string& output) {
  // One line a second: "[pid] 3.000  vm:.. size 32 mean 15.2us min 10.2us 50% 14.4us 90% 14.9us
  // 99% 26.9us max 1549.7us cnt 32620"; the first second (discovery, warm-up) is left out.
  DdsperfStats st;
  std::istringstream lines(output);
  std::string line;
  double weighted50 = 0.0, weighted99 = 0.0;
  bool first = true;
  while (std::getline(lines, line)) {
    if (line.find(" 50% ") == std::string::npos || line.find(" cnt ") == std::string::npos)
      continue;
    if (first) {
      first = false;
      continue;
    }
    std::istringstream words(line);
    std::string w, p50, p99, max;
    double count = 0.0;
    while (words >> w) {
      if (w == "50%") words >> p50;
      if (w == "99%") words >> p99;
      if (w == "max") words >> max;
      if (w == "cnt") words >> count;
    }
    const double a = DdsperfMicroseconds(p50), b = DdsperfMicroseconds(p99),
                 c = DdsperfMicroseconds(max);
    if (!(count > 0.0) || !std::isfinite(a) || !std::isfinite(b) || !std::isfinite(c)) continue;
    weighted50 += a * count, weighted99 += b * count;
    st.round_trips += static_cast<uint64_t>(count);
    st.max_us = std::max(st.max_us, c);
    ++st.seconds;
  }
  if (st.round_trips > 0) {
    st.p50_us = weighted50 / static_cast<double>(st.round_trips);
    st.p99_us = weighted99 / static_cast<double>(st.round_trips);
  }
  return st;
}

LatencyStats DdsperfOneHop(const DdsperfStats& st) {
  LatencyStats l;
  l.median_us = st.p50_us;
  l.p99_us = st.p99_us;
  l.p999_us = std::numeric_limits<double>::quiet_NaN();  // ddsperf does not print it
  l.max_us = st.max_us;
  l.lost = -1;  // ddsperf's ping-pong does not count lost round trips
  l.samples = static_cast<int>(st.round_trips);
  return l;
}

namespace {

// Cyclone's own ping-pong tool, both sides with crest's domain configuration (CYCLONEDDS_URI),
// best effort (as the realtime QoS), keep last 1 (ddsperf's ping-pong always is), a payload of the
// size crest's message has on the wire, the echo answering from its listener as crest's does.
LatencyStats PingDdsperf(const PingPongOptions& o, int domain) {
  if (std::system("command -v ddsperf > /dev/null 2>&1") != 0)
    throw InvalidSpec(
        "--backends ddsperf: ddsperf is not installed (apt-get install cyclonedds-tools)");
  const std::string config = tr::Bus::CycloneDdsConfig(BenchBus("cyclonedds", domain, true, o.qos));
  if (config.empty()) throw InvalidSpec("--backends ddsperf: this crest is built without Cyclone");
  // The bytes of the payload's fields (XCDR1, no padding at the end).
  const int size = o.payload == "loop_signals" ? 8 + 8 + 4 + 5 * 100 * 8 + 100 : 8 + 8 + 8 + 4;
  // About 30 000 round trips a second here: enough seconds for the samples, after one of warm-up.
  const int seconds = 2 + std::max(1, o.samples / 10000);
  const std::string d = std::to_string(domain);
  runtime::ProcessSupervisor pong;
  pong.Start("ddsperf pong",
             {"/bin/sh", "-c",
              "exec env CYCLONEDDS_URI=" + ShellQuote(config) + " ddsperf -u -i " + d + " -D " +
                  std::to_string(seconds + 3) + " pong listener > /dev/null 2>&1"});
  const std::string command = "CYCLONEDDS_URI=" + ShellQuote(config) + " ddsperf -u -i " + d +
                              " -D " + std::to_string(seconds) + " ping size " +
                              std::to_string(size) + " listener 2>&1";
  std::string output;
  if (FILE* f = popen(command.c_str(), "r")) {
    char buf[4096];
    for (size_t n; (n = fread(buf, 1, sizeof buf, f)) > 0;) output.append(buf, n);
    pclose(f);
  }
  pong.StopAll(std::chrono::seconds(5));
  const DdsperfStats st = ParseDdsperfPing(output);
  if (st.round_trips == 0)
    throw std::runtime_error("ddsperf ping measured nothing: " + output.substr(0, 400));
  return DdsperfOneHop(st);
}

template <typename T>
LatencyStats Measure(const PingPongOptions& o, const std::string& path, int domain) {
  if (path == "udp") return PingUdp<T>(o);
  if (path == "ddsperf") return PingDdsperf(o, domain);
  if (path == "memory") return PingMemory<T>(o, domain);
  if (const auto plus = path.find('+'); plus != std::string::npos) {
    if (o.security_dir.empty()) throw InvalidSpec("--backends " + path + " needs --secure");
    const std::string vendor = path.substr(0, plus);
    return PingBus<T>(o, vendor, vendor, domain, path.substr(plus + 1));
  }
  const auto dash = path.find('-');
  if (dash == std::string::npos) return PingBus<T>(o, path, path, domain);
  return PingBus<T>(o, path.substr(0, dash), path.substr(dash + 1), domain);
}

}  // namespace

const std::vector<std::string>& PingPongPaths() {
  static const std::vector<std::string> paths{"udp",
                                              "ddsperf",
                                              "memory",
                                              "fastdds",
                                              "cyclonedds",
                                              "fastdds-cyclonedds",
                                              "cyclonedds-fastdds",
                                              "fastdds+sign",
                                              "fastdds+encrypt",
                                              "cyclonedds+sign",
                                              "cyclonedds+encrypt"};
  return paths;
}

void MakeBenchSecurity(const std::string& dir, int domain_min, int domain_max) {
  security::InitOptions init;
  init.domain_min = domain_min;
  init.domain_max = domain_max;
  init.partition = "crest";
  init.days = 1;
  init.deploy = "crest bench transport --secure";
  init.force = true;
  security::Init(
      dir, {{"ping", {"bench_ping"}, {"bench_pong"}}, {"echo", {"bench_pong"}, {"bench_ping"}}},
      init);
}

std::string InterfaceFor(const std::string& interface, const std::string& peer) {
  if (!interface.empty() || peer.empty()) return interface.empty() ? "127.0.0.1" : interface;
  // The address this host sends to the peer from (no packet is sent: a UDP connect only routes).
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to = AddressOf(peer, 9, "--peer"), from{};
  socklen_t len = sizeof from;
  const bool routed = connect(fd, reinterpret_cast<sockaddr*>(&to), sizeof to) == 0 &&
                      getsockname(fd, reinterpret_cast<sockaddr*>(&from), &len) == 0;
  close(fd);
  if (!routed)
    throw InvalidSpec("--peer = " + peer + ": this host has no route to it (give --interface)");
  char buf[INET_ADDRSTRLEN];
  inet_ntop(AF_INET, &from.sin_addr, buf, sizeof buf);
  return buf;
}

void CheckPingPong(const PingPongOptions& o, const std::vector<std::string>& paths) {
  if (o.payload != "position" && o.payload != "loop_signals")
    throw InvalidSpec("--payload = " + o.payload + " must be position or loop_signals");
  if (o.samples < 100) throw InvalidSpec("--samples must be >= 100");
  if (o.qos != "realtime" && o.qos != "lockstep")
    throw InvalidSpec("--qos = " + o.qos + " must be realtime or lockstep");
  const auto& known = PingPongPaths();
  for (const auto& b : paths) {
    if (!o.peer.empty() && b != "udp" && b != "fastdds" && b != "cyclonedds")
      throw InvalidSpec("--backends: '" + b +
                        "' with --peer: across hosts crest bench measures "
                        "udp, fastdds or cyclonedds, one path a run (the far host's echo serves "
                        "one)");
    if (std::find(known.begin(), known.end(), b) == known.end()) {
      throw InvalidSpec("--backends: '" + b +
                        "' is not udp, ddsperf, memory, fastdds, cyclonedds, fastdds-cyclonedds, "
                        "cyclonedds-fastdds, or fastdds or cyclonedds with +sign or +encrypt");
    }
  }
}

LatencyStats MeasurePath(const PingPongOptions& o, const std::string& path, int domain) {
  return o.payload == "loop_signals" ? Measure<msg::LoopSignals>(o, path, domain)
                                     : Measure<msg::Position>(o, path, domain);
}

std::vector<std::string> EchoArguments(const EchoOptions& o) {
  std::vector<std::string> args{"--backend", o.backend,  "--payload",
                                o.payload,   "--domain", std::to_string(o.domain),
                                "--qos",     o.qos,      o.shared_memory ? "--shm" : "--no-shm"};
  if (!o.peer.empty()) args.insert(args.end(), {"--peer", o.peer, "--interface", o.interface});
  if (o.backend == "udp") args.insert(args.end(), {"--udp-port", std::to_string(o.udp_port)});
  if (!o.security_dir.empty())
    args.insert(args.end(), {"--security", o.security_dir, "--protection", o.protection});
  return args;
}

int RunEcho(const EchoOptions& o) {
  signal(SIGTERM, OnSignal);
  signal(SIGINT, OnSignal);
  if (o.backend == "udp") {
    EchoOptions udp = o;
    if (!udp.peer.empty() && udp.udp_port == 0) udp.udp_port = 7399;  // transport --peer's default
    return EchoUdp(udp);
  }
  return o.payload == "loop_signals" ? EchoBus<msg::LoopSignals>(o) : EchoBus<msg::Position>(o);
}

}  // namespace crest::experiments
