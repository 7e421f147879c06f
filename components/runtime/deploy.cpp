#include "runtime/deploy.hpp"

#include <sched.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "common/text_file.hpp"
#include "runtime/status_seal.hpp"

namespace crest::runtime {

Route RouteOf(const DeploySpec& spec, const ProcessSpec& process, const std::string& topic) {
  Route r;
  for (const HostSpec& h : spec.hosts) {
    for (const ProcessSpec& p : h.processes) {
      const bool same = &p == &process;
      for (const std::string& c : p.components) {
        if (!spec.catalog.Get(c).Uses(topic)) continue;
        (same ? r.local : r.external) = true;
      }
    }
  }
  if (LauncherDeclaration().Uses(topic)) r.external = true;
  return r;
}

std::string Placement(const DeploySpec& spec, const std::string& component) {
  const HostSpec* host = nullptr;
  const ProcessSpec* p = spec.ProcessOf(component, &host);
  return p ? component + " (process " + p->name + " on host " + host->name + ")" : component;
}

const HostSpec* ConfigurationHost(const DeploySpec& spec) {
  for (const HostSpec& h : spec.hosts)
    for (const ProcessSpec& p : h.processes)
      for (const std::string& c : p.components)
        for (const Port& port : LauncherDeclaration().publishes)
          if (spec.catalog.Get(c).Subscribes(port.topic)) return &h;
  return nullptr;
}

void RequireConfigurationHost(const DeploySpec& spec, const HostSpec* host,
                              const std::string& option, const std::string& where_instead) {
  const HostSpec* config_host = ConfigurationHost(spec);
  if (config_host == host) return;
  throw InvalidSpec(option + ": live updates are sent by the launcher of host " +
                    (config_host ? config_host->name : std::string("(none)")) +
                    ", where the controller runs; " + where_instead);
}

const HostSpec* DeploySpec::FindHost(const std::string& host_name) const {
  for (const HostSpec& h : hosts)
    if (h.name == host_name) return &h;
  return nullptr;
}

const ProcessSpec* DeploySpec::ProcessOf(const std::string& component,
                                         const HostSpec** host) const {
  for (const HostSpec& h : hosts) {
    for (const ProcessSpec& p : h.processes) {
      if (std::find(p.components.begin(), p.components.end(), component) != p.components.end()) {
        if (host) *host = &h;
        return &p;
      }
    }
  }
  return nullptr;
}

std::vector<std::string> DeploySpec::Components() const {
  std::vector<std::string> out;
  for (const HostSpec& h : hosts)
    for (const ProcessSpec& p : h.processes)
      out.insert(out.end(), p.components.begin(), p.components.end());
  return out;
}

uint64_t DeploySpec::Samples(double seconds) const {
  return static_cast<uint64_t>(std::llround(seconds * sample_rate_hz));
}

std::string DeploySpec::DdsPartition() const {
  return run_id.empty() ? partition : partition + "." + RunTag(run_id);
}

namespace {

using ComponentProcesses = std::map<std::string, std::string>;  // component -> its process

// Names that become DDS partitions and participant names: 1 to 64 of [A-Za-z0-9_.-].
void CheckName(io::StrictMap& m, const std::string& key, const std::string& name) {
  const bool ok = !name.empty() && name.size() <= 64 &&
                  std::all_of(name.begin(), name.end(), [](unsigned char c) {
                    return std::isalnum(c) || c == '_' || c == '-' || c == '.';
                  });
  if (!ok) {
    m.Fail(key, m.PathOf(key) + " = '" + name.substr(0, 64) + (name.size() > 64 ? "...'" : "'") +
                    " (" + std::to_string(name.size()) +
                    " characters) must be 1 to 64 letters, digits, '_', '-' or '.'");
  }
}

void ReadTiming(io::StrictMap& root, DeploySpec& d) {
  const std::string mode = root.String("mode");
  if (mode == "lockstep")
    d.mode = transport::Mode::kLockstep;
  else if (mode == "realtime")
    d.mode = transport::Mode::kRealtime;
  else
    root.Fail("mode", "mode = " + mode + " must be lockstep or realtime");
  d.sample_rate_hz = root.Number("sample_rate_hz");
  if (!(d.sample_rate_hz > 0.0 && d.sample_rate_hz <= kMaxSampleRateHz)) {
    root.Fail("sample_rate_hz", "sample_rate_hz = " + FormatNumber(d.sample_rate_hz) +
                                    " must be in (0, " + FormatNumber(kMaxSampleRateHz) + "]");
  }
  d.duration_s = root.Number("duration_s", d.duration_s);
  if (!(d.duration_s > 0.0 && d.duration_s <= kMaxRunS)) {
    root.Fail("duration_s", "duration_s = " + FormatNumber(d.duration_s) + " must be in (0, " +
                                FormatNumber(kMaxRunS) + "] s");
  }
  d.deadline_periods = root.Integer("deadline_periods", d.deadline_periods);
  if (d.deadline_periods < 1 || d.deadline_periods > 10000)
    root.Fail("deadline_periods", "deadline_periods must be in 1..10000");
  // Realtime: the stage needs at least one period to compute a command in; lockstep: none.
  d.latency_budget_samples = root.Integer(
      "latency_budget_samples", d.mode == transport::Mode::kRealtime ? kDefaultRealtimeBudget : 0);
  if (d.latency_budget_samples < 0 || d.latency_budget_samples > kMaxLatencyBudgetSamples) {
    root.Fail("latency_budget_samples",
              "latency_budget_samples = " + std::to_string(d.latency_budget_samples) +
                  " must be in 0.." + std::to_string(kMaxLatencyBudgetSamples));
  }
  if (auto certify = root.OptionalMap("certify")) {
    d.certify_delay = certify->String("delay", d.certify_delay);
    const std::string& c = d.certify_delay;
    const bool pade = c.rfind("pade:", 0) == 0 && c.size() > 5 &&
                      c.find_first_not_of("0123456789", 5) == std::string::npos;
    if (c != "exact" && c != "ignore" && !pade)
      certify->Fail("delay", "certify.delay = " + c + " must be exact, ignore or pade:N");
    certify->Finish();
  }
  auto rt = root.OptionalMap("realtime");
  if (!rt) return;
  d.realtime.priority = rt->Integer("priority", 0);
  if (d.realtime.priority < 0 || d.realtime.priority > 99)
    rt->Fail("priority", rt->PathOf("priority") + " must be in 0..99 (0: no SCHED_FIFO)");
  d.realtime.lock_memory = rt->Boolean("lock_memory", false);
  d.realtime.spin_us = rt->Number("spin_us", 0.0);
  if (!(d.realtime.spin_us >= 0.0 && d.realtime.spin_us < 1e6 / d.sample_rate_hz))
    rt->Fail("spin_us", rt->PathOf("spin_us") + " = " + FormatNumber(d.realtime.spin_us) +
                            " must be in [0, one period)");
  if (rt->Has("cpus")) {
    for (const double c : rt->Numbers("cpus")) {
      const bool whole = c == std::floor(c) && c >= 0.0 && c < CPU_SETSIZE;
      if (!whole || std::count(d.realtime.cpus.begin(), d.realtime.cpus.end(), static_cast<int>(c)))
        rt->Fail("cpus",
                 rt->PathOf("cpus") + ": " + FormatNumber(c) +
                     (whole ? " is given twice"
                            : " is not a CPU number 0.." + std::to_string(CPU_SETSIZE - 1)));
      d.realtime.cpus.push_back(static_cast<int>(c));
    }
  }
  rt->Finish();
}

void ReadMiddleware(io::StrictMap& root, DeploySpec& d, const std::filesystem::path& dir) {
  d.domain_id = root.Integer("domain_id", 0);
  if (d.domain_id < 0 || d.domain_id > 232) root.Fail("domain_id", "domain_id must be in 0..232");
  d.partition = root.String("partition", d.partition);
  CheckName(root, "partition", d.partition);
  d.qos_dir = dir / root.String("qos_dir", "qos");
  if (auto sec = root.OptionalMap("security")) {
    SecuritySpec security;
    security.dir = std::filesystem::absolute(dir / sec->String("dir"));
    const std::string p = sec->String("protection", "encrypt");
    const auto protection = security::ParseProtection(p);
    if (!protection)
      sec->Fail("protection", "security.protection = " + p + " must be encrypt or sign");
    security.protection = *protection;
    // Not required to exist yet (crest security init reads this file to make it): each
    // participant's files are checked before it is made (security::CheckIdentity).
    sec->Finish();
    d.security = security;
  }
  if (!std::filesystem::exists(d.qos_dir / "fastdds.xml") ||
      !std::filesystem::exists(d.qos_dir / "cyclonedds.xml")) {
    root.Fail("qos_dir",
              "qos_dir " + d.qos_dir.string() + " must hold fastdds.xml and cyclonedds.xml");
  }
}

// network: { interface, peers, multicast, shared_memory } over n.
transport::NetworkOptions ReadNetwork(io::StrictMap& m, transport::NetworkOptions n) {
  n.interface = m.String("interface", n.interface);
  if (m.Has("peers")) n.peers = m.Strings("peers");
  n.multicast = m.Boolean("multicast", n.multicast);
  n.shared_memory = m.Boolean("shared_memory", n.shared_memory);
  if (const std::string problem = transport::NetworkProblem(n); !problem.empty()) {
    const std::string key = problem.substr(0, problem.find_first_of("[ "));
    m.Fail(key, m.PathOf("") + problem);
  }
  m.Finish();
  return n;
}

ProcessSpec ReadProcess(io::StrictMap& p, const std::string& name, const Catalog& catalog,
                        ComponentProcesses& seen_components) {
  ProcessSpec process;
  process.name = name;
  process.bus = p.String("bus");
  if (process.bus != "memory" && process.bus != "fastdds" && process.bus != "cyclonedds")
    p.Fail("bus", p.PathOf("bus") + " = " + process.bus + " must be memory, fastdds or cyclonedds");
  process.components = p.Strings("components");
  if (process.components.empty()) p.Fail("components", p.PathOf("components") + " is empty");
  for (const std::string& c : process.components) {
    if (!catalog.Find(c)) {
      p.Fail("components", "unknown component '" + c + "' in " + p.PathOf("components") +
                               " (known: " + catalog.KindsText() + ")");
    }
    if (const auto [it, fresh] = seen_components.emplace(c, process.name); !fresh)
      p.Fail("components", "component " + c + " appears in processes " + it->second + " and " +
                               process.name + "; each runs once");
  }
  p.Finish();
  return process;
}

void ReadHosts(io::StrictMap& root, DeploySpec& d, const transport::NetworkOptions& network,
               ComponentProcesses& seen_components) {
  io::StrictMap hosts = root.Map("hosts");
  std::set<std::string> seen_processes;
  for (const std::string& host_name : hosts.Keys()) {
    CheckName(hosts, host_name, host_name);
    io::StrictMap h = hosts.Map(host_name);
    HostSpec host;
    host.name = host_name;
    host.network = network;
    if (auto n = h.OptionalMap("network")) {
      host.network = ReadNetwork(*n, network);
      host.network_key = n->PathOf("").substr(0, n->PathOf("").size() - 1);
    }
    io::StrictMap processes = h.Map("processes");
    for (const std::string& process_name : processes.Keys()) {
      if (!seen_processes.insert(process_name).second)
        processes.Fail(process_name, "process name " + process_name +
                                         " is used twice (names are unique across hosts)");
      CheckName(processes, process_name, process_name);
      io::StrictMap p = processes.Map(process_name);
      host.processes.push_back(ReadProcess(p, process_name, d.catalog, seen_components));
    }
    processes.Finish();
    h.Finish();
    d.hosts.push_back(std::move(host));
  }
  hosts.Finish();
  if (d.hosts.empty()) root.Fail("hosts", "hosts is empty");
}

// components: { kind: parameter file }: one for each component a process runs, and no other.
void ReadParams(io::StrictMap& root, DeploySpec& d, const std::filesystem::path& dir,
                const ComponentProcesses& seen_components) {
  io::StrictMap components = root.Map("components");
  for (const std::string& c : components.Keys()) {
    if (!seen_components.count(c))
      components.Fail(c, "parameters for " + c + ", which no process runs");
    const std::filesystem::path params = dir / components.String(c);
    if (const std::string why = TextFileProblem(params); !why.empty())
      components.Fail(c, "parameter file " + params.string() + " of " + c + ": " + why);
    d.params[c] = params;
  }
  for (const auto& [c, process_name] : seen_components) {
    if (!d.params.count(c))
      components.Fail(c, "no parameter file for " + c + " (components." + c + "), which process " +
                             process_name + " runs");
  }
  components.Finish();
}

// A memory-bus process must hold every peer of its topics. What the launcher reads (telemetry,
// answers) may stay inside: it only does not reach a launcher.
void CheckMemoryProcesses(const DeploySpec& d) {
  for (const HostSpec& h : d.hosts) {
    for (const ProcessSpec& p : h.processes) {
      if (p.bus != "memory") continue;
      for (const std::string& c : p.components) {
        for (const Port& port : d.catalog.Get(c).publishes) {
          const std::string topic(port.topic);
          if (RouteOf(d, p, topic).external && !LauncherDeclaration().Subscribes(topic)) {
            throw InvalidSpec(d.source.Locate(
                "hosts", "process " + p.name + " uses bus memory but topic " + topic +
                             " has peers in other processes; give it a DDS bus"));
          }
        }
      }
    }
  }
}

}  // namespace

DeploySpec LoadDeploy(const std::filesystem::path& file, const Catalog& catalog) {
  DeploySpec d;
  d.file = file;
  d.catalog = catalog;
  d.source = io::Source{file.string()};
  io::StrictMap root(io::LoadYamlFile(file, d.source), "", d.source);
  const std::filesystem::path dir = file.parent_path();
  d.name = root.String("name", file.stem().string());
  ReadTiming(root, d);
  ReadMiddleware(root, d, dir);
  transport::NetworkOptions network;
  if (auto n = root.OptionalMap("network")) network = ReadNetwork(*n, network);
  ComponentProcesses seen_components;
  ReadHosts(root, d, network, seen_components);
  ReadParams(root, d, dir, seen_components);
  root.Finish();
  CheckMemoryProcesses(d);
  return d;
}

void CheckRunnable(const DeploySpec& d) {
  // In lockstep the emulator steps inside the callback of the drive command it receives; with the
  // actuator in the same process the command arrives over the memory bus inside that very step,
  // which would re-enter it. Realtime steps the emulator on the rate loop instead.
  if (d.mode != transport::Mode::kLockstep) return;
  for (const HostSpec& h : d.hosts) {
    for (const ProcessSpec& p : h.processes) {
      const auto has = [&](const char* c) {
        return std::find(p.components.begin(), p.components.end(), c) != p.components.end();
      };
      if (has("plant_emulator") && has("actuator_output")) {
        throw InvalidSpec(d.source.Locate(
            "hosts",
            "process " + p.name +
                ": in lockstep plant_emulator and actuator_output cannot share a "
                "process (the drive command would re-enter the emulator's own step); use mode: "
                "realtime, or give the emulator its own process"));
      }
    }
  }
}

transport::BusOptions BusOptionsFor(const DeploySpec& spec, const HostSpec& host,
                                    const std::string& participant_name,
                                    const std::string& identity) {
  transport::BusOptions bus;
  bus.domain_id = spec.domain_id;
  bus.partition = spec.DdsPartition();
  bus.qos_dir = spec.qos_dir;
  bus.mode = spec.mode;
  bus.sample_rate_hz = spec.sample_rate_hz;
  bus.deadline_periods = spec.deadline_periods;
  bus.participant_name = participant_name;
  bus.network = host.network;
  if (spec.security) {
    bus.security = security::FilesOf(spec.security->dir, identity, spec.security->protection);
    security::CheckIdentity(*bus.security, identity, spec.domain_id);
  }
  return bus;
}

void OverrideSecurity(DeploySpec& spec, const std::filesystem::path& dir) {
  if (dir.empty()) return;
  const security::Protection p =
      spec.security ? spec.security->protection : security::Protection::kEncrypt;
  spec.security = SecuritySpec{std::filesystem::absolute(dir), p};
}

void CheckSecurable(const DeploySpec& spec) {
  if (!spec.security) return;
  std::string vendor, first;
  for (const HostSpec& h : spec.hosts) {
    for (const ProcessSpec& p : h.processes) {
      if (!std::all_of(p.name.begin(), p.name.end(),
                       [](unsigned char c) { return std::isalnum(c) || c == '_' || c == '-'; }) ||
          p.name == security::kOperator)
        throw InvalidSpec(spec.source.Locate(
            "hosts", "process " + p.name +
                         ": a secured deployment names its processes with [A-Za-z0-9_-] (and not " +
                         std::string(security::kOperator) + "): each is an identity"));
      if (p.bus == "memory") continue;
      if (vendor.empty()) {
        vendor = p.bus, first = p.name;
      } else if (p.bus != vendor) {
        throw InvalidSpec(spec.source.Locate(
            "security",
            "a secured deployment uses one DDS vendor: process " + first + " uses " + vendor +
                ", process " + p.name + " uses " + p.bus +
                " (a secure handshake between Fast DDS 2.9 and Cyclone DDS 0.10 succeeds only when "
                "Cyclone initiates it, so such a run would hang or lose a peer); use --bus " +
                vendor + " or run it unsecured"));
      }
    }
  }
}

std::vector<security::Grant> SecurityGrants(const DeploySpec& spec) {
  auto grant = [](const std::string& name, std::vector<const ComponentDeclaration*> declarations,
                  std::vector<std::string> publishes, std::vector<std::string> subscribes) {
    for (const ComponentDeclaration* d : declarations) {
      for (const Port& p : d->publishes) publishes.emplace_back(p.topic);
      for (const Port& p : d->subscribes) subscribes.emplace_back(p.topic);
    }
    for (auto* list : {&publishes, &subscribes}) {
      list->push_back(topics::kComponentStatus);
      std::sort(list->begin(), list->end());
      list->erase(std::unique(list->begin(), list->end()), list->end());
    }
    return security::Grant{name, publishes, subscribes};
  };
  std::vector<security::Grant> grants;
  for (const HostSpec& h : spec.hosts) {
    for (const ProcessSpec& p : h.processes) {
      std::vector<const ComponentDeclaration*> declarations;
      for (const std::string& c : p.components) declarations.push_back(&spec.catalog.Get(c));
      grants.push_back(grant(p.name, declarations, {}, {}));
    }
  }
  grants.push_back(
      grant(security::kOperator, {&LauncherDeclaration()}, {topics::kExcitationPlan}, {}));
  return grants;
}

void OverrideBuses(DeploySpec& spec, const std::string& overrides) {
  if (overrides.empty()) return;
  auto check = [](const std::string& bus) {
    if (bus != "fastdds" && bus != "cyclonedds" && bus != "memory")
      throw InvalidSpec("--bus " + bus + " must be fastdds, cyclonedds or memory");
  };
  if (overrides.find('=') == std::string::npos) {
    check(overrides);
    for (HostSpec& h : spec.hosts)
      for (ProcessSpec& p : h.processes) p.bus = overrides;
    return;
  }
  std::stringstream list(overrides);
  std::string item;
  while (std::getline(list, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw InvalidSpec("--bus '" + item + "' must be process=backend");
    const std::string name = item.substr(0, eq), bus = item.substr(eq + 1);
    check(bus);
    bool found = false;
    for (HostSpec& h : spec.hosts)
      for (ProcessSpec& p : h.processes)
        if (p.name == name) p.bus = bus, found = true;
    if (!found)
      throw InvalidSpec("--bus: no process named '" + name + "' in " + spec.file.string());
  }
}

void OverrideRate(DeploySpec& spec, double rate_hz) {
  if (rate_hz == 0.0) return;
  if (!(rate_hz > 0.0 && rate_hz <= kMaxSampleRateHz))
    throw InvalidSpec("--rate-hz " + FormatNumber(rate_hz) + " must be in (0, " +
                      FormatNumber(kMaxSampleRateHz) + "]");
  if (!(spec.realtime.spin_us < 1e6 / rate_hz))
    throw InvalidSpec("--rate-hz " + FormatNumber(rate_hz) + ": " + spec.file.string() +
                      "'s realtime.spin_us = " + FormatNumber(spec.realtime.spin_us) +
                      " is not shorter than the period, " + FormatNumber(1e6 / rate_hz) + " us");
  spec.sample_rate_hz = rate_hz;
}

void OverrideParams(DeploySpec& spec, const std::string& overrides) {
  if (overrides.empty()) return;
  std::stringstream list(overrides);
  std::string item;
  while (std::getline(list, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw InvalidSpec("--params '" + item + "' must be component=file");
    const std::string kind = item.substr(0, eq);
    const std::filesystem::path file = item.substr(eq + 1);
    if (!spec.params.count(kind))
      throw InvalidSpec("--params: " + spec.file.string() + " has no component " + kind);
    if (const std::string why = TextFileProblem(file); !why.empty())
      throw InvalidSpec("--params " + kind + "=" + file.string() + ": " + why);
    spec.params[kind] = file;
  }
}

}  // namespace crest::runtime
