#pragma once
// The in-process backend: components composed into one process exchange messages through
// preallocated ring buffers, with the same QoS semantics as the DDS backends (depth, transient
// local history for late joiners, deadline watchdog). Channels are keyed by domain id, partition
// and topic, so other domains or partitions see nothing.

#include <memory>

#include "transport/backend.hpp"
#include "transport/qos_xml.hpp"

namespace crest::transport {

struct BusOptions;
std::unique_ptr<BusBackend> CreateMemoryBackend(const BusOptions& options, QosTable qos);

}  // namespace crest::transport
