#include "transport/validation.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace crest::transport {
namespace {

// Checks every field generically: floating-point values finite, char arrays terminated.
#define CREST_CHECK_SCALAR(type, name)                            \
  if constexpr (std::is_floating_point_v<type>) {                 \
    if (!std::isfinite(m.name)) return #name " is not finite";    \
  }
#define CREST_CHECK_ARRAY(type, name, size)                                                 \
  if constexpr (std::is_floating_point_v<type>) {                                           \
    for (const type v : m.name)                                                             \
      if (!std::isfinite(v)) return #name " has a non-finite entry";                        \
  } else if constexpr (std::is_same_v<type, char>) {                                        \
    if (std::find(m.name.begin(), m.name.end(), '\0') == m.name.end())                      \
      return #name " is not NUL-terminated";                                                \
  }
#define CREST_CHECK_STRING(name) \
  if (m.name.size() > kMaxControllerJsonBytes) return #name " exceeds 1 MiB";
#define CREST_DEFINE_FIELD_CHECK(Name)                                           \
  const char* CheckFields(const messages::Name& m) noexcept {                    \
    CREST_FIELDS_##Name(CREST_CHECK_SCALAR, CREST_CHECK_ARRAY, CREST_CHECK_STRING) \
    return nullptr;                                                              \
  }
CREST_MESSAGES(CREST_DEFINE_FIELD_CHECK)
#undef CREST_DEFINE_FIELD_CHECK

}  // namespace

const char* Validate(const messages::EncoderCounts& m) noexcept { return CheckFields(m); }
const char* Validate(const messages::Position& m) noexcept { return CheckFields(m); }
const char* Validate(const messages::ControlEffort& m) noexcept { return CheckFields(m); }
const char* Validate(const messages::DriveCommand& m) noexcept { return CheckFields(m); }
const char* Validate(const messages::Setpoint& m) noexcept { return CheckFields(m); }

const char* Validate(const messages::LoopSignals& m) noexcept {
  if (m.count == 0 || m.count > messages::kLoopBlockSamples) return "count outside 1..100";
  for (uint32_t i = 0; i < m.count; ++i)
    if (m.reset[i] > 1) return "reset flag is not 0 or 1";
  return CheckFields(m);
}

const char* Validate(const messages::ExcitationPlan& m) noexcept {
  if (m.kind > 3) return "kind outside 0..3";
  if (m.lines > messages::kMaxPlanLines) return "lines exceeds 256";
  if (m.sweep_law > 1) return "sweep_law is not 0 or 1";
  if (const char* e = CheckFields(m)) return e;
  for (uint32_t i = 0; i < m.lines; ++i)
    if (!(m.frequency_hz[i] > 0.0)) return "frequency_hz of a line is not positive";
  if (m.amplitude_m < 0.0) return "amplitude_m is negative";
  return nullptr;
}

const char* Validate(const messages::FrequencyResponse& m) noexcept {
  if (const char* e = CheckFields(m)) return e;
  if (!(m.frequency_hz > 0.0)) return "frequency_hz is not positive";
  if (m.coherence < 0.0 || m.coherence > 1.0 + 1e-9) return "coherence outside [0, 1]";
  return nullptr;
}

const char* Validate(const messages::ControllerConfig& m) noexcept {
  if (m.kind != 1 && m.kind != 2) return "kind is not 1 (fractions) or 2 (controller file)";
  if (const char* e = CheckFields(m)) return e;
  if (m.kind == 1 && (m.gamma < 0.0 || m.gamma > 1.0 || m.p < 0.0 || m.p > 1.0))
    return "gamma or p outside [0, 1]";
  if (m.kind == 2 && m.controller_json.empty()) return "controller_json is empty";
  return nullptr;
}

const char* Validate(const messages::ConfigStatus& m) noexcept {
  if (m.state != 1 && m.state != 2) return "state is not 1 (accepted) or 2 (rejected)";
  return CheckFields(m);
}

const char* Validate(const messages::ComponentStatus& m) noexcept {
  if (m.state > 5) return "state outside 0..5";
  return CheckFields(m);
}

}  // namespace crest::transport
