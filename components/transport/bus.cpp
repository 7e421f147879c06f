#include "transport/bus.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>

#include <algorithm>
#include <cctype>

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
  if (!IsIpv4(name) && (!name_like || address_like))
    return "interface = '" + name +
           "' is neither an IPv4 address nor an interface name (lo, eth0, 127.0.0.1)";
  return "";
}

std::optional<std::string> LocalInterfaceAddress(const std::string& interface) {
  for (const auto& [name, address] : LocalInterfaces())
    if (interface == name || interface == address) return address;
  return std::nullopt;
}

std::string LocalInterfaceProblem(const std::string& interface) {
  if (LocalInterfaceAddress(interface)) return "";
  return "'" + interface + "' is no IPv4 address or interface of this host (it has " +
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
