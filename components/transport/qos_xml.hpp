#pragma once
// QoS files in the OMG DDS-XML syntax (qos_library / qos_profile / datawriter_qos,
// datareader_qos), the vendor-neutral form of crest's topic-class QoS: deploy/qos/cyclonedds.xml.
// Cyclone DDS 0.10 has no QoS provider of its own (it arrived after 0.10, in the same syntax), so
// crest reads the file and applies it through the C API; the memory backend reads it too. Fast
// DDS reads its own profile format (deploy/qos/fastdds.xml); a test checks the two agree.

#include <filesystem>
#include <map>

#include "transport/qos.hpp"

namespace crest::transport {

// The QoS of every topic class in one mode.
using QosTable = std::map<TopicClass, QosPolicy>;

// Reads the profiles "samples.lockstep", "samples.realtime", "configuration", "telemetry" and
// "health" of library "crest". Each profile's datawriter_qos and datareader_qos must be present and
// equal. Throws InvalidSpec "file: profile ...: ..." for anything missing, unknown or malformed.
QosTable LoadDdsXmlQos(const std::filesystem::path& file, Mode mode);

// The folder with crest's QoS files: $CREST_QOS_DIR, else the source tree's deploy/qos, else the
// installed share/crest/qos.
std::filesystem::path DefaultQosDir();

}  // namespace crest::transport
