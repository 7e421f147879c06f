#include "transport/qos.hpp"

#include <sstream>

namespace crest::transport {

std::string_view ToString(TopicClass c) {
  switch (c) {
    case TopicClass::kSamples:
      return "samples";
    case TopicClass::kConfiguration:
      return "configuration";
    case TopicClass::kTelemetry:
      return "telemetry";
    case TopicClass::kHealth:
      return "health";
  }
  return "samples";
}

std::string_view ToString(Mode m) { return m == Mode::kLockstep ? "lockstep" : "realtime"; }

std::string ProfileName(TopicClass c, Mode m) {
  if (c == TopicClass::kSamples) return "samples." + std::string(ToString(m));
  return std::string(ToString(c));
}

std::string QosPolicy::Describe() const {
  std::ostringstream out;
  out << (reliable ? "RELIABLE" : "BEST_EFFORT") << ", "
      << (keep_all ? "KEEP_ALL" : "KEEP_LAST " + std::to_string(depth));
  if (max_samples >= 0) out << " (max " << max_samples << ")";
  out << ", " << (transient_local ? "TRANSIENT_LOCAL" : "VOLATILE");
  if (deadline) out << ", deadline " << deadline->count() << " ns";
  if (liveliness_lease) out << ", liveliness lease " << liveliness_lease->count() << " ns";
  return out.str();
}

}  // namespace crest::transport
