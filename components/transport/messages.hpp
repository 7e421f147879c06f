#pragma once
// The crest topic types as plain C++ structs: what components read and write. The wire types are
// generated from idl/crest.idl at build time for each vendor; every backend converts field by field
// and checks at compile time that each field's type and array size match the generated type, so
// this file and the IDL cannot drift apart. Field meanings and units are documented in the IDL.
//
// Each message is declared by a field list: F(type, name) a scalar, A(type, name, size) a fixed
// array, S(name) a string (only ControllerConfig::controller_json, off the real-time path).

#include <array>
#include <cstdint>
#include <string>

namespace crest::messages {

inline constexpr int kLoopBlockSamples = 100;
inline constexpr int kMaxPlanLines = 256;
inline constexpr int kNameLength = 64;
inline constexpr int kReasonLength = 256;

#define CREST_FIELDS_EncoderCounts(F, A, S) \
  F(uint64_t, k) F(int64_t, stamp_ns) F(int64_t, counts) F(uint32_t, flags)
#define CREST_FIELDS_Position(F, A, S) \
  F(uint64_t, k) F(int64_t, stamp_ns) F(double, position_m) F(uint32_t, flags)
#define CREST_FIELDS_ControlEffort(F, A, S) \
  F(uint64_t, k) F(int64_t, stamp_ns) F(double, effort) F(uint32_t, flags)
#define CREST_FIELDS_DriveCommand(F, A, S) \
  F(uint64_t, k) F(int64_t, stamp_ns) F(double, command) F(uint32_t, flags)
#define CREST_FIELDS_Setpoint(F, A, S)                                              \
  F(uint64_t, k) F(int64_t, stamp_ns) F(double, position_m) F(double, velocity_m_s) \
  F(double, acceleration_m_s2)
#define CREST_FIELDS_LoopSignals(F, A, S)                                                \
  F(uint64_t, k) F(int64_t, stamp_ns) F(uint32_t, count) A(double, r, ::crest::messages::kLoopBlockSamples) \
  A(double, y, ::crest::messages::kLoopBlockSamples) A(double, n, ::crest::messages::kLoopBlockSamples)                         \
  A(double, e, ::crest::messages::kLoopBlockSamples) A(double, u, ::crest::messages::kLoopBlockSamples)                         \
  A(uint8_t, reset, ::crest::messages::kLoopBlockSamples)
#define CREST_FIELDS_ExcitationPlan(F, A, S)                                                 \
  F(uint64_t, k) F(int64_t, stamp_ns) F(uint32_t, plan_id) F(uint8_t, kind)                  \
  F(uint64_t, start_k) F(double, amplitude_m) F(uint32_t, lines)                             \
  A(double, frequency_hz, ::crest::messages::kMaxPlanLines) A(double, amplitude_scale, ::crest::messages::kMaxPlanLines)           \
  A(double, phase_rad, ::crest::messages::kMaxPlanLines) F(uint32_t, settle_cycles) F(uint32_t, measure_cycles) \
  A(uint32_t, line_settle_cycles, ::crest::messages::kMaxPlanLines)                          \
  A(uint32_t, line_measure_cycles, ::crest::messages::kMaxPlanLines)                         \
  F(double, sweep_start_hz) F(double, sweep_end_hz) F(double, sweep_duration_s)              \
  F(uint8_t, sweep_law) F(uint32_t, periods) F(uint32_t, discard_periods)                    \
  F(uint64_t, period_samples)
#define CREST_FIELDS_FrequencyResponse(F, A, S)                                             \
  F(uint64_t, k) F(int64_t, stamp_ns) F(uint32_t, plan_id) F(uint32_t, index)               \
  F(double, frequency_hz) F(double, s_re) F(double, s_im) F(double, t_re) F(double, t_im)   \
  F(double, l_re) F(double, l_im) F(double, coherence) A(double, harmonic_db, 3)
#define CREST_FIELDS_ControllerConfig(F, A, S)                                                \
  F(uint64_t, k) F(int64_t, stamp_ns) F(uint32_t, config_id) F(uint8_t, kind) F(double, gamma) \
  F(double, p) S(controller_json)
#define CREST_FIELDS_ConfigStatus(F, A, S)                                                  \
  F(uint64_t, k) F(int64_t, stamp_ns) F(uint32_t, config_id) F(uint8_t, state)              \
  F(uint64_t, applied_at_k) A(char, reason, ::crest::messages::kReasonLength)
#define CREST_FIELDS_ComponentStatus(F, A, S)                                               \
  F(uint64_t, k) F(int64_t, stamp_ns) A(char, name, ::crest::messages::kNameLength) F(uint8_t, state)          \
  F(uint64_t, samples) F(uint64_t, late) F(uint64_t, missed_deadlines)                      \
  F(uint64_t, sequence_gaps) F(uint64_t, invalid_dropped) F(uint64_t, failed_writes) F(double, rate_hz)                \
  F(double, step_time_last_us) F(double, step_time_max_us) A(char, last_error, ::crest::messages::kReasonLength)

// X(Name) for every message type, in one fixed order (MessageType follows it).
#define CREST_MESSAGES(X)                                                                       \
  X(EncoderCounts) X(Position) X(ControlEffort) X(DriveCommand) X(Setpoint) X(LoopSignals)     \
  X(ExcitationPlan) X(FrequencyResponse) X(ControllerConfig) X(ConfigStatus) X(ComponentStatus)

#define CREST_DECLARE_SCALAR(type, name) type name{};
#define CREST_DECLARE_ARRAY(type, name, size) std::array<type, size> name{};
#define CREST_DECLARE_STRING(name) std::string name;
#define CREST_DECLARE_MESSAGE(Name) \
  struct Name {                     \
    CREST_FIELDS_##Name(CREST_DECLARE_SCALAR, CREST_DECLARE_ARRAY, CREST_DECLARE_STRING) \
    bool operator==(const Name&) const = default; \
  };
CREST_MESSAGES(CREST_DECLARE_MESSAGE)
#undef CREST_DECLARE_MESSAGE

enum class MessageType : uint8_t {
#define CREST_ENUM_ENTRY(Name) k##Name,
  CREST_MESSAGES(CREST_ENUM_ENTRY)
#undef CREST_ENUM_ENTRY
};

// Flags (bit masks) of the sample messages.
inline constexpr uint32_t kFlagValid = 1u << 0;
inline constexpr uint32_t kFlagResetFired = 1u << 1;    // ControlEffort
inline constexpr uint32_t kFlagSaturated = 1u << 1;     // EncoderCounts, DriveCommand
inline constexpr uint32_t kFlagDeviceError = 1u << 2;   // EncoderCounts
inline constexpr uint32_t kFlagSlewLimited = 1u << 2;   // DriveCommand
inline constexpr uint32_t kFlagWatchdogSafe = 1u << 3;  // DriveCommand: the actuator's safe value
inline constexpr uint32_t kFlagStopSafe = 1u << 4;      // DriveCommand: ... written at shutdown (with kFlagWatchdogSafe)

// Copies a C string into a fixed char array, truncating and always NUL-terminating.
template <size_t N>
void SetText(std::array<char, N>& field, const std::string& text) {
  const size_t n = text.size() < N - 1 ? text.size() : N - 1;
  for (size_t i = 0; i < n; ++i) field[i] = text[i];
  for (size_t i = n; i < N; ++i) field[i] = '\0';
}
template <size_t N>
std::string Text(const std::array<char, N>& field) {
  size_t n = 0;
  while (n < N && field[n] != '\0') ++n;
  return std::string(field.data(), n);
}

}  // namespace crest::messages
