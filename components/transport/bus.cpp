#include "transport/bus.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>

#include <algorithm>
#include <cctype>
#include <iterator>

#include "common/errors.hpp"
#include "transport/memory/memory_backend.hpp"
#include "transport/qos_xml.hpp"
#ifdef CREST_HAVE_FASTDDS
#include "transport/fastdds/fastdds_backend.hpp"
#endif
#ifdef CREST_HAVE_CYCLONEDDS
#include "transport/cyclonedds/cyclonedds_backend.hpp"
#endif

namespace crest::transport {

namespace {

bool IsIpv4(const std::string& text) {
  in_addr probe{};
  return inet_pton(AF_INET, text.c_str(), &probe) == 1;
}

// "10.213.77.0/24": the subnet's address and mask (host order), else nullopt.
std::optional<std::pair<uint32_t, uint32_t>> Subnet(const std::string& text) {
  const size_t slash = text.find('/');
  if (slash == std::string::npos || slash + 1 >= text.size() || text.size() - slash > 3)
    return std::nullopt;
  const std::string bits = text.substr(slash + 1);
  if (!std::all_of(bits.begin(), bits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  const int prefix = std::stoi(bits);
  in_addr net{};
  if (prefix > 32 || inet_pton(AF_INET, text.substr(0, slash).c_str(), &net) != 1)
    return std::nullopt;
  const uint32_t mask = prefix == 0 ? 0u : ~0u << (32 - prefix);
  return std::pair{ntohl(net.s_addr) & mask, mask};
}

// The IPv4 interfaces of this host: (name, address).
std::vector<std::pair<std::string, std::string>> LocalInterfaces() {
  std::vector<std::pair<std::string, std::string>> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (ifaddrs* i = list; i; i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET) continue;
    char buf[INET_ADDRSTRLEN];
    inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr, buf, sizeof buf);
    out.emplace_back(i->ifa_name, buf);
  }
  freeifaddrs(list);
  return out;
}

}  // namespace

std::string QosPolicyName(uint32_t id) {
  static const char* const kNames[] = {"INVALID",
                                       "USER_DATA",
                                       "DURABILITY",
                                       "PRESENTATION",
                                       "DEADLINE",
                                       "LATENCY_BUDGET",
                                       "OWNERSHIP",
                                       "OWNERSHIP_STRENGTH",
                                       "LIVELINESS",
                                       "TIME_BASED_FILTER",
                                       "PARTITION",
                                       "RELIABILITY",
                                       "DESTINATION_ORDER",
                                       "HISTORY",
                                       "RESOURCE_LIMITS",
                                       "ENTITY_FACTORY",
                                       "WRITER_DATA_LIFECYCLE",
                                       "READER_DATA_LIFECYCLE",
                                       "TOPIC_DATA",
                                       "GROUP_DATA",
                                       "TRANSPORT_PRIORITY",
                                       "LIFESPAN",
                                       "DURABILITY_SERVICE"};
  return id < std::size(kNames) ? kNames[id] : "policy " + std::to_string(id);
}

std::string QosConflict::Describe() const {
  return topic + ": " + (reader ? "a reader here requests" : "a writer here offers") + " " +
         policy + " " + (reader ? "that a writer" : "that a reader") +
         " of the topic elsewhere does not match (" + std::to_string(count) +
         " incompatible match" + (count == 1 ? "" : "es") +
         "; DDS connects neither): the hosts' QoS files differ";
}

void QosConflictLog::Remember(uint64_t endpoint, const std::string& topic) {
  std::lock_guard<std::mutex> lock(mutex_);
  topics_[endpoint] = topic;
}

void QosConflictLog::Add(uint64_t endpoint, bool reader, uint32_t policy_id, uint64_t total) {
  // Another partition is another run on the domain (runs are kept apart so), not a conflict:
  // Cyclone DDS reports it as an incompatible PARTITION, Fast DDS does not.
  if (policy_id == kPartitionPolicyId) return;
  std::lock_guard<std::mutex> lock(mutex_);
  QosConflict& c = conflicts_[{endpoint, reader}];
  c.reader = reader;
  c.policy = QosPolicyName(policy_id);
  c.count = std::max(c.count, total);
}

// The topic named when it is asked for: the middleware may call back before the endpoint's
// creation returned (and Remember was called).
std::vector<QosConflict> QosConflictLog::Conflicts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<QosConflict> out;
  for (const auto& [key, c] : conflicts_) {
    out.push_back(c);
    const auto it = topics_.find(key.first);
    out.back().topic = it == topics_.end() ? "a topic" : it->second;
  }
  return out;
}

std::string NetworkProblem(const NetworkOptions& network) {
  for (size_t i = 0; i < network.peers.size(); ++i) {
    if (!IsIpv4(network.peers[i]))
      return "peers[" + std::to_string(i) + "] = '" + network.peers[i] +
             "' is not an IPv4 address (four numbers 0 to 255: 192.168.10.20)";
  }
  const std::string& name = network.interface;
  const bool name_like =
      !name.empty() && name.size() < IFNAMSIZ && std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' ||
               c == '@' || c == ':';
      });
  // A name of digits and dots is a mistyped address ("999.1.1.1"), not an interface.
  const bool address_like = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) || c == '.';
  });
  if (!IsIpv4(name) && !Subnet(name) && (!name_like || address_like))
    return "interface = '" + name +
           "' is neither an IPv4 address, an interface name nor a subnet (127.0.0.1, eth0, "
           "192.168.10.0/24)";
  return "";
}

std::optional<std::string> LocalInterfaceAddress(const std::string& interface) {
  const auto subnet = Subnet(interface);
  for (const auto& [name, address] : LocalInterfaces()) {
    if (interface == name || interface == address) return address;
    in_addr a{};
    if (subnet && inet_pton(AF_INET, address.c_str(), &a) == 1 &&
        (ntohl(a.s_addr) & subnet->second) == subnet->first)
      return address;
  }
  return std::nullopt;
}

std::string LocalInterfaceProblem(const std::string& interface) {
  if (LocalInterfaceAddress(interface)) return "";
  return "'" + interface + "' is no IPv4 address, interface or subnet of this host (it has " +
         LocalInterfacesText() + ")";
}

std::string LocalInterfacesText() {
  std::string out;
  for (const auto& [name, address] : LocalInterfaces())
    out += (out.empty() ? "" : ", ") + name + " " + address;
  return out.empty() ? "none with IPv4" : out;
}

std::vector<std::string> Bus::Backends() {
  std::vector<std::string> b{"memory"};
#ifdef CREST_HAVE_FASTDDS
  b.push_back("fastdds");
#endif
#ifdef CREST_HAVE_CYCLONEDDS
  b.push_back("cyclonedds");
#endif
  return b;
}

std::string Bus::CycloneDdsConfig([[maybe_unused]] const BusOptions& options) {
#ifdef CREST_HAVE_CYCLONEDDS
  return CycloneDdsDomainConfig(options);
#else
  return {};
#endif
}

Bus::~Bus() = default;

std::unique_ptr<Bus> Bus::Create(const BusOptions& input) {
  BusOptions options = input;
  if (options.qos_dir.empty()) options.qos_dir = DefaultQosDir();
  if (options.domain_id < 0 || options.domain_id > 232) {
    throw InvalidSpec("bus.domain_id",
                      "domain id " + std::to_string(options.domain_id) + " outside 0..232");
  }
  if (!(options.sample_rate_hz > 0.0) || options.deadline_periods < 1) {
    throw InvalidSpec("bus.deadline_periods",
                      "the samples deadline needs a positive rate and deadline_periods >= 1");
  }
  // Every backend applies the same topic-class semantics; the realtime samples deadline follows the
  // rate: deadline_periods sample periods.
  auto with_rate = [&](QosTable table) {
    if (options.mode == Mode::kRealtime)
      table[TopicClass::kSamples].deadline = RealtimeSamplesDeadline(options);
    return table;
  };
  if (options.backend !=
      "memory") {  // before any DDS entity: a bad address is named, not waited on
    if (const std::string problem = NetworkProblem(options.network); !problem.empty())
      throw InvalidSpec("bus.network", "bus.network." + problem);
    if (const std::string problem = LocalInterfaceProblem(options.network.interface);
        !problem.empty())
      throw InvalidSpec("bus.network.interface", "bus.network.interface = " + problem);
    // A subnet is this host's address in it (one deploy file's interface for every host).
    if (Subnet(options.network.interface))
      options.network.interface = *LocalInterfaceAddress(options.network.interface);
  }
  std::unique_ptr<BusBackend> backend;
  if (options.backend == "memory") {
    backend = CreateMemoryBackend(
        options, with_rate(LoadDdsXmlQos(options.qos_dir / "cyclonedds.xml", options.mode)));
  } else if (options.backend == "fastdds") {
#ifdef CREST_HAVE_FASTDDS
    backend = CreateFastDdsBackend(options);
#else
    throw InvalidSpec("bus.backend", "bus backend fastdds is not built into this crest");
#endif
  } else if (options.backend == "cyclonedds") {
#ifdef CREST_HAVE_CYCLONEDDS
    backend = CreateCycloneDdsBackend(
        options, with_rate(LoadDdsXmlQos(options.qos_dir / "cyclonedds.xml", options.mode)));
#else
    throw InvalidSpec("bus.backend", "bus backend cyclonedds is not built into this crest");
#endif
  } else {
    throw InvalidSpec("bus.backend",
                      "bus backend '" + options.backend + "' is not memory, fastdds or cyclonedds");
  }
  return std::unique_ptr<Bus>(new Bus(std::move(options), std::move(backend)));
}

}  // namespace crest::transport
