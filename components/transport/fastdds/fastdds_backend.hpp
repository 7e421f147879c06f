#pragma once
// The Fast DDS 2.9 backend. QoS comes from deploy/qos/fastdds.xml (Fast's own profile syntax).
// Data sharing is off on every endpoint; shared memory between Fast processes is optional; with
// multicast off, discovery is unicast to the configured peers only.

#include <memory>

#include "transport/backend.hpp"

namespace crest::transport {

struct BusOptions;
std::unique_ptr<BusBackend> CreateFastDdsBackend(const BusOptions& options);

}  // namespace crest::transport
