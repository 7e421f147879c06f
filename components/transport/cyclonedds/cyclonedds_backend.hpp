#pragma once
// The Cyclone DDS 0.10 backend, on its C API (Debian 12 has no Cyclone C++ binding). QoS comes
// from deploy/qos/cyclonedds.xml through crest's DDS-XML reader; the domain configuration
// (interface, peers, multicast) is built from the deploy options. Data representation is XCDR1,
// the only one that interoperates with Fast DDS 2.9.

#include <memory>
#include <string>

#include "transport/backend.hpp"
#include "transport/qos_xml.hpp"

namespace crest::transport {

struct BusOptions;
std::unique_ptr<BusBackend> CreateCycloneDdsBackend(const BusOptions& options, QosTable qos);
// The domain configuration the backend creates its domain with (interface, peers, multicast,
// watermarks, tracing, security), as XML.
std::string CycloneDdsDomainConfig(const BusOptions& options);

}  // namespace crest::transport
