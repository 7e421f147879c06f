// crest-udp-floor: the raw-UDP floor of a five-process realtime loop (crest bench realtime runs it
// beside each deployment run; it is a benchmark, not a component).
//
//   crest-udp-floor --rate-hz 4000 --seconds 10 [--budget 2] [--priority 0]
//                   [--processes emulator,encoder,controller,actuator,identifier]
//                   [--lockstep-ahead A] [--receive-thread 0|1]
//
// The topology and payloads of deploy/local-realtime.yaml over plain sockets on 127.0.0.1, with
// nothing computed: an emulator whose rate loop ticks as crest's does (absolute deadlines,
// clock_nanosleep, every period served, timer slack off) and sends the encoder counts (32 bytes,
// the CDR size of EncoderCounts) each tick; an encoder that answers each with a position (32 B);
// a controller that answers each with an effort (32 B) and sends a loop-signal block (4128 B, 100
// samples) to the identifier every 100 samples; an actuator that answers each effort with a drive
// command (32 B) back to the emulator; the identifier, which reads the blocks. Each process blocks
// in recv on one socket: one thread, no hand-off, the fewest system calls a sample can cost.
// --processes groups the roles as a deployment does (composed.yaml:
// emulator,encoder+controller+actuator,identifier): roles in one process pass their messages by
// a call, as crest's memory bus does, and only the hops between processes are datagrams.
//
// Prints one JSON object: the emulator's periods, wake-ups late by more than a period, deadline
// misses (ticks k whose drive command for k - budget had not come: as crest's stage, the counts
// of k + 1 go out at tick k, so a command has budget + 1 periods), the wake-up lateness and the
// encoder-to-drive latency (percentiles, us), and the CPU time of the five processes (wait4).
//
// --receive-thread 1: the emulator takes its drive commands on a second thread blocked in recv, as
// crest's emulator takes them on its middleware's receive thread (each command then wakes a
// thread, and the actuator pays for the wake-up), instead of draining its socket at each tick.
// It measures what that structure costs (crest bench realtime's floor is the default).
//
// --lockstep-ahead A: the floor of a lockstep run instead (crest bench lockstep runs it). No
// clock: the emulator sends the counts of sample k as soon as the command for k - A is back, A
// samples in flight as crest's emulator keeps its plant's delay plus the latency budget ahead,
// for rate x seconds samples; it prints the samples per wall-clock second, the round trip
// (counts out -> command back) and the CPU time.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <pthread.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "runtime/latency_histogram.hpp"

namespace {

using crest::runtime::LatencyHistogram;

constexpr size_t kSmall = 32;    // EncoderCounts, Position, ControlEffort, DriveCommand
constexpr size_t kBlock = 4128;  // LoopSignals (100 samples)
constexpr uint64_t kBlockSamples = 100;
constexpr uint64_t kStop = ~uint64_t{0};

enum Role { kEmulator, kEncoder, kController, kActuator, kIdentifier, kRoles };
const char* const kNames[kRoles] = {"emulator", "encoder", "controller", "actuator", "identifier"};

struct Message {
  uint64_t k;
  int64_t stamp_ns;
  uint32_t to;  // the role it is for
};

int64_t Now() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

[[noreturn]] void Die(const char* what) {
  std::fprintf(stderr, "crest-udp-floor: %s: %s\n", what, std::strerror(errno));
  std::exit(2);
}

// The processes (groups of roles) and one socket each on 127.0.0.1.
struct Layout {
  std::vector<std::vector<Role>> groups;
  std::array<int, kRoles> group_of{};
  std::vector<int> fd;
  std::vector<sockaddr_in> at;
  void Open() {
    for (size_t g = 0; g < groups.size(); ++g) {
      const int s = socket(AF_INET, SOCK_DGRAM, 0);
      if (s < 0) Die("socket");
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      if (bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) Die("bind 127.0.0.1");
      socklen_t n = sizeof a;
      getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
      fd.push_back(s);
      at.push_back(a);
    }
  }
};

struct Figures {
  uint64_t periods = 0, missed_wakeups = 0, deadline_misses = 0;
  LatencyHistogram lateness, encoder_to_drive;
  std::vector<int64_t> sent;    // when the counts of sample k left the emulator
  int64_t newest_command = -1;  // with --receive-thread 1: written by it, read by the tick's
  int64_t NewestCommand() { return std::atomic_ref<int64_t>(newest_command).load(); }
};

// One process: the roles of its group. A message for a role of the same group is a call, for
// another group's a datagram to that group's socket.
class Process {
 public:
  Process(const Layout& layout, int group, Figures* figures)
      : layout_(layout), group_(group), figures_(figures) {}

  void Deliver(const Message& m, size_t size) {
    const int to = layout_.group_of[m.to];
    if (to == group_) return Handle(m);
    std::array<char, kBlock> buf{};
    std::memcpy(buf.data(), &m, sizeof m);
    sendto(layout_.fd[static_cast<size_t>(group_)], buf.data(), size, 0,
           reinterpret_cast<const sockaddr*>(&layout_.at[static_cast<size_t>(to)]),
           sizeof layout_.at[0]);
  }

  // What each role does with a message for it: answer with the next hop's.
  void Handle(Message m) {
    const Role r = static_cast<Role>(m.to);
    if (m.k == kStop) stopped_ = true;
    switch (r) {
      case kEncoder:
        return Deliver({m.k, m.stamp_ns, kController}, kSmall);
      case kController:
        Deliver({m.k, m.stamp_ns, kActuator}, kSmall);
        if (m.k == kStop || (m.k + 1) % kBlockSamples == 0)
          Deliver({m.k, m.stamp_ns, kIdentifier}, kBlock);
        return;
      case kActuator:
        return Deliver({m.k, m.stamp_ns, kEmulator}, kSmall);
      case kEmulator:
        if (figures_ && m.k < figures_->sent.size()) {
          figures_->encoder_to_drive.Add(Now() - figures_->sent[m.k]);
          std::atomic_ref<int64_t>(figures_->newest_command)
              .store(std::max(figures_->newest_command, static_cast<int64_t>(m.k)));
        }
        return;
      default:
        return;  // the identifier reads
    }
  }

  // Every datagram waiting (non-blocking), or the next one (blocking, 5 s at most: a process whose
  // emulator is gone ends). False once the stop has come through.
  bool Receive(bool block) {
    std::array<char, kBlock> buf{};
    for (;;) {
      const ssize_t n = recv(layout_.fd[static_cast<size_t>(group_)], buf.data(), buf.size(),
                             block ? 0 : MSG_DONTWAIT);
      if (n >= static_cast<ssize_t>(sizeof(Message))) {
        Message m;
        std::memcpy(&m, buf.data(), sizeof m);
        if (m.to < kRoles) Handle(m);
        if (block) return !stopped_;
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        if (!block) return !stopped_;
        std::fprintf(stderr, "crest-udp-floor: process %d heard nothing for 5 s\n", group_);
        std::exit(1);
      }
      if (n < 0 && errno != EINTR) Die("recv");
    }
  }
  bool stopped() const { return stopped_; }

 private:
  const Layout& layout_;
  int group_;
  Figures* figures_;
  bool stopped_ = false;
};

void Relay(const Layout& layout, int group) {
  const timeval patience{5, 0};
  setsockopt(layout.fd[static_cast<size_t>(group)], SOL_SOCKET, SO_RCVTIMEO, &patience,
             sizeof patience);
  Process p(layout, group, nullptr);
  while (p.Receive(true)) {
  }
}

Figures Emulate(const Layout& layout, double rate_hz, uint64_t periods, uint64_t budget,
                int priority, bool receive_thread) {
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  if (priority > 0) {
    sched_param sp{};
    sp.sched_priority = priority;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0)
      std::fprintf(stderr, "crest-udp-floor: SCHED_FIFO %d not permitted\n", priority);
  }
  Figures f;
  f.sent.assign(periods + 1, 0);
  Process p(layout, layout.group_of[kEmulator], &f);
  // --receive-thread 1: the drive commands are taken by a second thread blocked in recv, as a
  // middleware's receive thread takes them in crest's emulator (each one then wakes it, and its
  // sender pays for the wake-up); by default the tick drains the socket without blocking.
  std::thread receiver;
  if (receive_thread) {
    const timeval patience{5, 0};
    setsockopt(layout.fd[static_cast<size_t>(layout.group_of[kEmulator])], SOL_SOCKET, SO_RCVTIMEO,
               &patience, sizeof patience);
    receiver = std::thread([&] {
      Process rx(layout, layout.group_of[kEmulator], &f);
      while (rx.Receive(true)) {
      }
    });
  }
  const double period_ns = 1e9 / rate_hz;
  const int64_t one_period = std::llround(period_ns);
  const int64_t start = Now();
  const auto deadline_of = [&](uint64_t k) {
    return start + std::llround(static_cast<double>(k) * period_ns);
  };
  // As crest's emulator: the counts of sample 0 before the first tick, then at tick s the command
  // for s - budget is due and the counts of s + 1 go out (budget + 1 periods to close the loop).
  f.sent[0] = Now();
  p.Deliver({0, f.sent[0], kEncoder}, kSmall);
  uint64_t period = 1;
  while (period <= periods) {
    const int64_t deadline = deadline_of(period);
    timespec ts{static_cast<time_t>(deadline / 1000000000),
                static_cast<long>(deadline % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const int64_t now = Now();
    for (; period <= periods && deadline_of(period) <= now; ++period) {
      const int64_t late = now - deadline_of(period);
      f.lateness.Add(late);
      f.missed_wakeups += late > one_period ? 1 : 0;
      // The tick of sample k = period - 1: the command for k - budget must be here.
      const uint64_t k = period - 1;
      if (!receive_thread) p.Receive(false);
      if (k >= budget && f.NewestCommand() < static_cast<int64_t>(k - budget)) ++f.deadline_misses;
      if (k + 1 < f.sent.size()) {
        f.sent[k + 1] = Now();
        p.Deliver({k + 1, f.sent[k + 1], kEncoder}, kSmall);
      }
      ++f.periods;
    }
  }
  // The last commands, then the stop down the chain (and back to the receiver, which then ends).
  const int64_t until = Now() + 20 * one_period;
  while (Now() < until) {
    if (receive_thread) {
      const timespec t{0, static_cast<long>(std::min<int64_t>(until - Now(), 1000000))};
      nanosleep(&t, nullptr);
    } else {
      p.Receive(false);
    }
  }
  p.Deliver({kStop, Now(), kEncoder}, kSmall);
  if (receiver.joinable()) receiver.join();
  return f;
}

// The lockstep floor: as many samples as fast as the chain passes them, at most `ahead` counts
// out whose command has not come back.
Figures Lockstep(const Layout& layout, uint64_t samples, uint64_t ahead, double* wall_s) {
  const timeval patience{5, 0};
  setsockopt(layout.fd[static_cast<size_t>(layout.group_of[kEmulator])], SOL_SOCKET, SO_RCVTIMEO,
             &patience, sizeof patience);
  Figures f;
  f.sent.assign(samples, 0);
  Process p(layout, layout.group_of[kEmulator], &f);
  const int64_t start = Now();
  uint64_t next = 0;
  const auto send_ahead = [&] {
    for (; next < samples && next < static_cast<uint64_t>(f.newest_command + 1) + ahead; ++next) {
      f.sent[next] = Now();
      p.Deliver({next, f.sent[next], kEncoder}, kSmall);
    }
  };
  send_ahead();
  while (f.newest_command + 1 < static_cast<int64_t>(samples)) {
    p.Receive(true);
    send_ahead();
  }
  *wall_s = static_cast<double>(Now() - start) / 1e9;
  f.periods = samples;
  p.Deliver({kStop, Now(), kEncoder}, kSmall);
  return f;
}

// "emulator,encoder+controller+actuator,identifier": the processes, each its roles joined by '+'.
bool ParseGroups(const std::string& text, Layout& layout) {
  std::array<bool, kRoles> seen{};
  std::vector<Role> group;
  std::string name;
  for (size_t i = 0; i <= text.size(); ++i) {
    const char c = i < text.size() ? text[i] : ',';
    if (c != '+' && c != ',') {
      name += c;
      continue;
    }
    int r = 0;
    while (r < kRoles && name != kNames[r]) ++r;
    if (r == kRoles || seen[static_cast<size_t>(r)]) return false;
    seen[static_cast<size_t>(r)] = true;
    group.push_back(static_cast<Role>(r));
    layout.group_of[static_cast<size_t>(r)] = static_cast<int>(layout.groups.size());
    name.clear();
    if (c == ',') layout.groups.push_back(group), group.clear();
  }
  return std::all_of(seen.begin(), seen.end(), [](bool b) { return b; });
}

std::string Percentiles(const LatencyHistogram& h) {
  char text[200];
  std::snprintf(text, sizeof text,
                "{\"n\": %llu, \"p50_us\": %.3f, \"p99_us\": %.3f, \"p999_us\": %.3f, "
                "\"max_us\": %.3f}",
                static_cast<unsigned long long>(h.count()), h.QuantileUs(0.5), h.QuantileUs(0.99),
                h.QuantileUs(0.999), static_cast<double>(h.max_ns()) / 1e3);
  return text;
}

double Seconds(const timeval& t) {
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) / 1e6;
}

}  // namespace

int main(int argc, char** argv) {
  double rate_hz = 4000.0, seconds = 5.0;
  long budget = 2, priority = 0, lockstep_ahead = 0;
  bool receive_thread = false;
  std::string groups = "emulator,encoder,controller,actuator,identifier";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--processes") {
      groups = argv[i + 1];
      continue;
    }
    char* end = nullptr;
    const double v = std::strtod(argv[i + 1], &end);
    if (*end != '\0' || !std::isfinite(v)) {
      std::fprintf(stderr, "crest-udp-floor: %s '%s' is not a number\n", key.c_str(), argv[i + 1]);
      return 2;
    }
    if (key == "--rate-hz" && v >= 1.0 && v <= 200000.0) {
      rate_hz = v;
    } else if (key == "--seconds" && v > 0.0 && v <= 3600.0) {
      seconds = v;
    } else if (key == "--budget" && v >= 0.0 && v <= 1000.0) {
      budget = static_cast<long>(v);
    } else if (key == "--priority" && v >= 0.0 && v <= 99.0) {
      priority = static_cast<long>(v);
    } else if (key == "--lockstep-ahead" && v >= 1.0 && v <= 512.0 && v == std::floor(v)) {
      lockstep_ahead = static_cast<long>(v);
    } else if (key == "--receive-thread" && (v == 0.0 || v == 1.0)) {
      receive_thread = v == 1.0;
    } else {
      std::fprintf(stderr,
                   "crest-udp-floor: %s %s: unknown or out of range (--rate-hz 1..200000, "
                   "--seconds (0, 3600], --budget 0..1000, --priority 0..99, "
                   "--lockstep-ahead 1..512, --receive-thread 0 or 1)\n",
                   key.c_str(), argv[i + 1]);
      return 2;
    }
  }
  if (argc % 2 == 0) {
    std::fprintf(stderr,
                 "usage: crest-udp-floor --rate-hz HZ --seconds S [--budget D] [--priority P] "
                 "[--processes emulator,encoder+controller+actuator,identifier] "
                 "[--lockstep-ahead A] [--receive-thread 0|1]\n");
    return 2;
  }
  Layout layout;
  if (!ParseGroups(groups, layout)) {
    std::fprintf(stderr,
                 "crest-udp-floor: --processes '%s' must name each of emulator, encoder, "
                 "controller, actuator, identifier once (processes apart by ',', roles of one "
                 "process joined by '+')\n",
                 groups.c_str());
    return 2;
  }
  layout.Open();
  const uint64_t periods = static_cast<uint64_t>(std::llround(seconds * rate_hz));
  int pipe_fd[2];
  if (pipe(pipe_fd) != 0) Die("pipe");
  const int emulator = layout.group_of[kEmulator];
  const size_t n = layout.groups.size();
  std::vector<pid_t> pids(n);
  // The relays first (they block in recv), the emulator's process last.
  for (size_t g = n; g-- > 0;) {
    if (static_cast<int>(g) == emulator) continue;
    pids[g] = fork();
    if (pids[g] < 0) Die("fork");
    if (pids[g] == 0) {
      Relay(layout, static_cast<int>(g));
      _exit(0);
    }
  }
  pids[static_cast<size_t>(emulator)] = fork();
  if (pids[static_cast<size_t>(emulator)] < 0) Die("fork");
  if (pids[static_cast<size_t>(emulator)] == 0) {
    std::string json;
    if (lockstep_ahead > 0) {
      double wall_s = 0.0;
      const Figures f = Lockstep(layout, std::max<uint64_t>(periods, 1),
                                 static_cast<uint64_t>(lockstep_ahead), &wall_s);
      char rate[120];
      std::snprintf(rate, sizeof rate, ", \"wall_s\": %.6f, \"samples_per_s\": %.1f", wall_s,
                    static_cast<double>(f.periods) / wall_s);
      json = "{\"lockstep_ahead\": " + std::to_string(lockstep_ahead) +
             ", \"periods\": " + std::to_string(f.periods) + rate +
             ", \"round_trip\": " + Percentiles(f.encoder_to_drive);
    } else {
      const Figures f = Emulate(layout, rate_hz, periods, static_cast<uint64_t>(budget),
                                static_cast<int>(priority), receive_thread);
      json = "{\"periods\": " + std::to_string(f.periods) +
             ", \"missed_wakeups\": " + std::to_string(f.missed_wakeups) +
             ", \"deadline_misses\": " + std::to_string(f.deadline_misses) +
             ", \"lateness\": " + Percentiles(f.lateness) +
             ", \"encoder_to_drive\": " + Percentiles(f.encoder_to_drive);
    }
    if (write(pipe_fd[1], json.data(), json.size()) != static_cast<ssize_t>(json.size())) _exit(2);
    _exit(0);
  }
  close(pipe_fd[1]);
  std::string json;
  std::array<char, 1024> buf{};
  for (ssize_t got; (got = read(pipe_fd[0], buf.data(), buf.size())) > 0;)
    json.append(buf.data(), static_cast<size_t>(got));
  double cpu_s = 0.0;
  int failed = 0;
  std::string processes;
  for (size_t g = 0; g < n; ++g) {
    int status = 0;
    rusage use{};
    if (wait4(pids[g], &status, 0, &use) != pids[g] || !WIFEXITED(status) ||
        WEXITSTATUS(status) != 0)
      ++failed;
    const double cpu = Seconds(use.ru_utime) + Seconds(use.ru_stime);
    cpu_s += cpu;
    std::string name;
    for (const Role r : layout.groups[g])
      name += (name.empty() ? "" : "+") + std::string(kNames[r]);
    char one[120];
    std::snprintf(one, sizeof one, "%s\"%s\": %.6f", g ? ", " : "", name.c_str(), cpu);
    processes += one;
  }
  if (failed || json.empty()) {
    std::fprintf(stderr, "crest-udp-floor: %d of the %zu processes failed\n", failed, n);
    return 1;
  }
  char tail[300];
  std::snprintf(tail, sizeof tail,
                ", \"rate_hz\": %.17g, \"seconds\": %.17g, \"budget\": %ld, \"priority\": %ld, "
                "\"receive_thread\": %s, \"cpu_s\": %.6f, \"cpu_us_per_sample\": %.4f, "
                "\"cpu_s_per_process\": {",
                rate_hz, seconds, budget, priority, receive_thread ? "true" : "false", cpu_s,
                periods ? 1e6 * cpu_s / static_cast<double>(periods) : 0.0);
  std::printf("%s%s%s}}\n", json.c_str(), tail, processes.c_str());
  return 0;
}
