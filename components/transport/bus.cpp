#include "transport/bus.hpp"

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
