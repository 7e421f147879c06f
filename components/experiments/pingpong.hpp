#pragma once
// Ping-pong latency over a bus backend or a raw UDP socket (the floor), same payloads (crest bench
// transport). One-hop latency is half the round trip, from Write to the data arriving in the
// reader's listener. Both ends answer from their listeners, as ddsperf's ping-pong does and as
// crest's components step (a thread hop to a waiting application thread would add a scheduler
// wake-up per hop); the raw-UDP loop sends and receives on its one thread. The echo side of every
// network path runs in a separate process (echo_command, e.g. `crest bench echo`, with the echo's
// options appended); the memory backend is measured the way crest composes components: writer and
// reader stepping in one thread. Lost round trips are counted.

#include <cstdint>
#include <string>
#include <vector>

namespace crest::experiments {

struct PingPongOptions {
  int samples = 5000;
  int warmup = 500;
  std::string payload = "position";       // position (small) or loop_signals (4 kB)
  std::string qos = "realtime";           // the samples QoS class: realtime or lockstep
  bool shared_memory = true;              // Fast DDS's shared-memory transport
  std::vector<std::string> echo_command;  // argv of the echo process, without its options
  // A security folder with identities "ping" and "echo" (MakeBenchSecurity): what the secured
  // paths ("cyclonedds+sign", "fastdds+encrypt") authenticate with.
  std::string security_dir;
  // Across hosts: the far host's address, where `crest bench echo --peer <this host>` runs (no
  // echo is started here); this host's interface toward it (empty: the address the kernel sends
  // to the peer from) and the raw-UDP echo's port there.
  std::string peer, interface;
  int udp_port = 7399;
};

// The secured paths: a DDS path with "+sign" or "+encrypt" (DDS-Security with that protection;
// one vendor: secured mixed-vendor runs are refused, deploy/README.md).
// A security folder for the bench in dir: identities ping (publishes bench_ping, reads bench_pong)
// and echo (the reverse), on domains [domain_min, domain_max].
void MakeBenchSecurity(const std::string& dir, int domain_min, int domain_max);

struct LatencyStats {
  double median_us = 0, p99_us = 0, p999_us = 0, max_us = 0;  // one hop; NaN: not measured
  int lost = 0;                                               // -1: not counted (ddsperf)
  int samples = 0;  // round trips measured (0: the options' samples)
  // Where the lost ones were (the first 20, counted from the first warm-up round trip) and how
  // many of them fell in the warm-up: a loss that only the first round trips see is discovery's.
  std::vector<int> lost_at;
  int lost_in_warmup = 0;
};

// What ddsperf's ping prints once a second, over the seconds after the first: round trips, their
// median and p99 (each second's, weighted by its count: ddsperf prints no percentile over the
// whole run) and the largest. ddsperf's latencies are already one hop: it records half of each
// round trip (`(tnow - source_timestamp) / 2` in its process_pong), so they compare with crest's
// one-hop figures as printed.
struct DdsperfStats {
  uint64_t round_trips = 0;
  int seconds = 0;
  double p50_us = 0, p99_us = 0, max_us = 0;
};
DdsperfStats ParseDdsperfPing(const std::string& output);
// ddsperf's figures as a path's one-hop latency: as printed, no p99.9, losses not counted (-1).
LatencyStats DdsperfOneHop(const DdsperfStats& st);

// The paths crest bench transport knows: udp (the raw-socket floor), ddsperf (Cyclone's own
// ping-pong, the vendor's floor), memory, fastdds, cyclonedds and the mixed ones (writer vendor -
// echo vendor).
const std::vector<std::string>& PingPongPaths();

// Throws InvalidSpec naming the option (--payload, --samples, --qos, --backends).
void CheckPingPong(const PingPongOptions& o, const std::vector<std::string>& paths);

// Measures one path on DDS domain `domain` (ignored by udp and memory).
LatencyStats MeasurePath(const PingPongOptions& o, const std::string& path, int domain);

// The echo process: returns every ping as a pong until SIGTERM or SIGINT.
struct EchoOptions {
  std::string backend;  // udp or a bus backend
  std::string payload = "position";
  int domain = 200;
  int udp_port = 0;
  bool shared_memory = true;
  std::string qos = "realtime";
  std::string security_dir, protection;  // secured with identity "echo" when set
  std::string interface,
      peer;  // on a far host: its interface and the measuring host (none: loopback)
};

// The interface a bench end uses toward peer: interface when given, else the address this host
// sends to peer from ("127.0.0.1" without a peer). Throws InvalidSpec without a route.
std::string InterfaceFor(const std::string& interface, const std::string& peer);
// The echo's options as echo_command appends them.
std::vector<std::string> EchoArguments(const EchoOptions& o);
int RunEcho(const EchoOptions& o);

}  // namespace crest::experiments
