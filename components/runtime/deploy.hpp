#pragma once
// Deploy files: which components run in which process on which host, over which bus.
//
//   name: local
//   mode: lockstep                 # lockstep | realtime
//   sample_rate_hz: 20000          # (0, 200000]
//   duration_s: 0.5                # default run length, (0, 86400] s (--duration-s overrides)
//   latency_budget_samples: 2      # D, 0..256: the command computed from sample k drives the
//                                  # stage over k + D -> k + D + 1 (default 0 lockstep, 2 realtime)
//   certify: { delay: exact }      # the controller's certificate must cover the loop's delay
//                                  # exactly (default); ignore (the paper's delay-free
//                                  # certificate) or pade:N accepts that one too, and says so
//   domain_id: 10
//   partition: crest               # 1 to 64 of [A-Za-z0-9_.-], as host and process names
//   qos_dir: qos                   # relative to this file: fastdds.xml and cyclonedds.xml
//   network: { interface: 127.0.0.1, peers: [127.0.0.1], multicast: false, shared_memory: true }
//   realtime: { priority: 0, lock_memory: false, spin_us: 0, cpus: [] }
//                                  # realtime mode: SCHED_FIFO priority of the loop's threads (the
//                                  # rate loop, a driver's threads; 0: none), the CPUs they run on
//                                  # ([]: any) and mlockall, each applied when permitted, else a
//                                  # warning; spin_us: wake that early and spin to the deadline
//   hosts:
//     local:
//       processes:
//         emulator:   { bus: cyclonedds, components: [plant_emulator] }
//         controller: { bus: fastdds, components: [reset_controller] }
//         ...
//   components:                    # each component's parameter file (shared, not copied)
//     plant_emulator: params/plant_emulator.yaml
//     reset_controller: params/reset_controller.yaml
//
// A host may override network (interface, peers) for its processes. Everything is checked when
// the file is loaded, before any process starts.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/limits.hpp"
#include "io/strict_yaml.hpp"
#include "runtime/ports.hpp"
#include "transport/bus.hpp"

namespace crest::runtime {

struct ProcessSpec {
  std::string name;
  // memory | fastdds | cyclonedds (memory: every component must be in this process)
  std::string bus;
  std::vector<std::string> components;
};

struct HostSpec {
  std::string name;
  transport::NetworkOptions network;
  std::string network_key = "network";  // where network was read ("hosts.stage.network")
  std::vector<ProcessSpec> processes;
};

// How the processes of a realtime deployment run their rate loop.
struct RealtimeSpec {
  int priority = 0;          // SCHED_FIFO 1..99 for the rate-loop thread; 0: the normal scheduler
  bool lock_memory = false;  // mlockall(MCL_CURRENT | MCL_FUTURE) once the DDS entities exist
  double spin_us = 0.0;      // wake this long before each deadline and spin to it (0: sleep only)
  std::vector<int> cpus;     // the CPUs the loop's threads run on (sched_setaffinity); empty: any
};

inline constexpr int kDefaultRealtimeBudget = 2;

// security: { dir: DIR, protection: encrypt|sign }: DDS-Security for every participant, with the
// files crest security init made in DIR (relative to the deploy file).
struct SecuritySpec {
  std::filesystem::path dir;
  security::Protection protection = security::Protection::kEncrypt;
};

struct DeploySpec {
  io::Source source;
  std::filesystem::path file;
  std::string name;
  transport::Mode mode = transport::Mode::kLockstep;
  double sample_rate_hz = 20000.0;
  double duration_s = 1.0;
  int deadline_periods = 4;
  // D: the command computed from sample k is applied at the stage's tick k + D (logical execution
  // time). A loop with D samples more delay than the plant's own: the design is made for it.
  int latency_budget_samples = 0;
  // certify.delay: the delay treatment of a certificate the deployment accepts besides "exact"
  // ("exact": none other; "ignore" or "pade:N"). The gate is crest launch's (registry).
  std::string certify_delay = "exact";
  RealtimeSpec realtime;
  int domain_id = 0;
  std::string partition = "crest";
  // The run's id, its secret (runtime/status_seal.hpp): crest launch --run-id or CREST_RUN_ID,
  // else a fresh one on a single host (a multi-host run needs the same one given on every host).
  // Its tag is appended to the partition ("crest.<tag>"), so that two runs on one domain never see
  // each other, and it keys the seal of every status. Empty: the partition alone (processes started
  // without a launcher or a run id, e.g. by systemd without CREST_RUN_ID).
  std::string run_id;
  std::filesystem::path qos_dir;
  std::optional<SecuritySpec> security;  // none: unsecured
  std::vector<HostSpec> hosts;
  std::map<std::string, std::filesystem::path> params;  // component -> parameter file
  Catalog catalog;  // the kinds it was checked against: their declarations route its topics

  // The process hosting a component, and its host.
  const ProcessSpec* ProcessOf(const std::string& component, const HostSpec** host = nullptr) const;
  const HostSpec* FindHost(const std::string& name) const;
  std::vector<std::string> Components() const;
  // The DDS partition its participants use: partition, or partition.RunTag(run_id).
  std::string DdsPartition() const;
  uint64_t Samples(double duration_s) const;
};

// Parses and checks the file: keys, modes, hosts and processes, every component named once and
// declared in the catalog, every parameter file present. Throws InvalidSpec "file:line: ...".
DeploySpec LoadDeploy(const std::filesystem::path& file, const Catalog& catalog);

// What a loadable deploy file may still not run as processes: in lockstep, the plant emulator and
// the actuator in one process. crest launch and every process check it; throws InvalidSpec.
void CheckRunnable(const DeploySpec& spec);

// The bus options of a participant on `host` of a deployment (domain, partition, QoS, mode, rate,
// the host's network, and in a secured deployment the identity's files, checked here: InvalidSpec
// naming the file and the fault before any participant exists); the backend is left to the
// caller. identity: the process's name, or security::kOperator for crest launch.
transport::BusOptions BusOptionsFor(const DeploySpec& spec, const HostSpec& host,
                                    const std::string& participant_name,
                                    const std::string& identity);

// --security DIR: secures the deployment with DIR's files (the deploy file's protection, else
// encrypt). Empty: unchanged.
void OverrideSecurity(DeploySpec& spec, const std::filesystem::path& dir);
// What a secured deployment needs that its layout may not give: every DDS process on one vendor
// (secure Fast DDS <-> Cyclone DDS handshakes fail with these versions: ../DDS-NOTES.md) and
// process names that can be identities. Throws InvalidSpec; nothing for an unsecured one.
void CheckSecurable(const DeploySpec& spec);
// What each identity of a deployment may publish and subscribe, as its components declare their
// ports (with component_status, which every participant writes and reads): one grant per process,
// and the operator's (the launcher's endpoints, controller updates and excitation plans).
std::vector<security::Grant> SecurityGrants(const DeploySpec& spec);

// Applies "--bus B" (every process) or "--bus proc=B,proc2=B2" (some processes); throws
// InvalidSpec for an unknown process or backend.
void OverrideBuses(DeploySpec& spec, const std::string& overrides);
// "--rate-hz R": the deployment at another sample rate (0: the deploy file's), checked as the
// deploy file's sample_rate_hz is (and its realtime.spin_us against the new period). Throws
// InvalidSpec.
void OverrideRate(DeploySpec& spec, double rate_hz);
// "kind=file,...": another parameter file for these components (crest identify writes the
// identifier's). Throws InvalidSpec for an unknown component or a missing file.
void OverrideParams(DeploySpec& spec, const std::string& overrides);

// Where a process reads and writes a topic: the in-process memory bus for peers in the same
// process, the process's DDS bus for peers elsewhere (and the launcher, always elsewhere).
struct Route {
  bool local = false;     // some peer in this process
  bool external = false;  // some peer in another process (or the launcher)
};
Route RouteOf(const DeploySpec& spec, const ProcessSpec& process, const std::string& topic);

// "reset_controller (process controller on host analysis)": a component with where the deployment
// places it (the name alone when it has none), for messages about what is missing.
std::string Placement(const DeploySpec& spec, const std::string& component);

// The host whose launcher writes what the launchers publish (controller_config: --update, the
// scope's tuning): the host of the components that read it, the controller's (nullptr when none
// does). Only that launcher writes it, and its reader admits that writer alone, proven before the
// start (issue 35, finding 1; with several hosts the gate once admitted any writer heard first).
const HostSpec* ConfigurationHost(const DeploySpec& spec);
// Throws InvalidSpec "<option>: live updates are sent by the launcher of host H, where the
// controller runs; <where_instead>" when host is not the configuration host.
void RequireConfigurationHost(const DeploySpec& spec, const HostSpec* host,
                              const std::string& option, const std::string& where_instead);

}  // namespace crest::runtime
