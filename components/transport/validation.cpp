#include "transport/validation.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "transport/wire_fields.hpp"

namespace crest::transport {
namespace {

enum class FieldProblem { kNone, kNotFinite, kNonFiniteEntry, kUnterminated, kTooLong };

// Every field checked by its type: floating-point values finite, char arrays terminated, strings
// within kMaxControllerJsonBytes.
template <typename T>
FieldProblem ProblemOf(const T& v) noexcept {
  if constexpr (std::is_floating_point_v<T>) {
    return std::isfinite(v) ? FieldProblem::kNone : FieldProblem::kNotFinite;
  } else {
    return FieldProblem::kNone;
  }
}
template <typename T, size_t N>
FieldProblem ProblemOf(const std::array<T, N>& a) noexcept {
  if constexpr (std::is_floating_point_v<T>) {
    for (const T v : a)
      if (!std::isfinite(v)) return FieldProblem::kNonFiniteEntry;
  } else if constexpr (std::is_same_v<T, char>) {
    if (std::find(a.begin(), a.end(), '\0') == a.end()) return FieldProblem::kUnterminated;
  }
  return FieldProblem::kNone;
}
FieldProblem ProblemOf(const std::string& s) noexcept {
  return s.size() > kMaxControllerJsonBytes ? FieldProblem::kTooLong : FieldProblem::kNone;
}

#define CREST_CHECK_FIELD(name)               \
  switch (ProblemOf(m.name)) {                \
    case FieldProblem::kNone:                 \
      break;                                  \
    case FieldProblem::kNotFinite:            \
      return #name " is not finite";          \
    case FieldProblem::kNonFiniteEntry:       \
      return #name " has a non-finite entry"; \
    case FieldProblem::kUnterminated:         \
      return #name " is not NUL-terminated";  \
    case FieldProblem::kTooLong:              \
      return #name " exceeds 1 MiB";          \
  }
#define CREST_DEFINE_FIELD_CHECK(Name)                          \
  const char* CheckFields(const messages::Name& m) noexcept {   \
    CREST_WIRE_FIELDS_##Name(CREST_CHECK_FIELD) return nullptr; \
  }
CREST_WIRE_MESSAGES(CREST_DEFINE_FIELD_CHECK)
#undef CREST_DEFINE_FIELD_CHECK
#undef CREST_CHECK_FIELD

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
  if (static_cast<uint8_t>(m.kind) > static_cast<uint8_t>(messages::PlanKind::kMultisine))
    return "kind outside 0..3";
  if (m.lines > messages::kMaxPlanLines) return "lines exceeds 256";
  if (m.sweep_law != messages::SweepLaw::kLinear && m.sweep_law != messages::SweepLaw::kLogarithmic)
    return "sweep_law is not 0 (linear) or 1 (logarithmic)";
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
  using messages::ConfigKind;
  if (m.kind != ConfigKind::kFractions && m.kind != ConfigKind::kControllerFile &&
      m.kind != ConfigKind::kReference)
    return "kind is not 1 (fractions), 2 (controller file) or 3 (reference)";
  if (const char* e = CheckFields(m)) return e;
  if (m.kind == ConfigKind::kFractions &&
      (m.gamma < 0.0 || m.gamma > 1.0 || m.p < 0.0 || m.p > 1.0))
    return "gamma or p outside [0, 1]";
  if ((m.kind == ConfigKind::kControllerFile || m.kind == ConfigKind::kReference) &&
      m.document.empty())
    return "document is empty";
  return nullptr;
}

const char* Validate(const messages::ConfigStatus& m) noexcept {
  if (m.state != messages::ConfigState::kAccepted && m.state != messages::ConfigState::kRejected)
    return "state is not 1 (accepted) or 2 (rejected)";
  return CheckFields(m);
}

const char* Validate(const messages::ComponentStatus& m) noexcept {
  if (static_cast<uint8_t>(m.state) > static_cast<uint8_t>(messages::ComponentState::kFailed))
    return "state outside 0..5";
  return CheckFields(m);
}

}  // namespace crest::transport
