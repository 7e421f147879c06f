#pragma once
// The crest topic types as plain C++ structs: what components read and write, one struct per topic
// (topic names in transport/topics.hpp). Units are in the field names or beside them.
//
// The wire types are generated from idl/crest.idl at build time for each vendor. The backends
// convert field by field from the list in transport/wire_fields.hpp, which is checked at compile
// time to name every field of each struct here, and each backend checks every field's type and
// array size against its generated type: this file, the list and the IDL cannot drift apart.
//
// Every payload carries the sample index k and stamp_ns: in lockstep the virtual time k T, in
// realtime CLOCK_MONOTONIC of the publishing host, in nanoseconds.

#include <array>
#include <cstdint>
#include <string>
#include <tuple>
#include <type_traits>

namespace crest::messages {

inline constexpr int kLoopBlockSamples = 100;
inline constexpr int kMaxPlanLines = 256;
inline constexpr int kNameLength = 64;
inline constexpr int kReasonLength = 256;
inline constexpr int kSealLength = 16;

// The flags of one message type, a bit set on the wire (uint32). Each message has its own flag
// enumeration, so a flag of one message cannot be set on or read from another.
template <typename Flag>
struct Flags {
  static_assert(std::is_enum_v<Flag> && std::is_same_v<std::underlying_type_t<Flag>, uint32_t>);
  uint32_t bits = 0;

  constexpr Flags() = default;
  constexpr Flags(Flag f) : bits(static_cast<uint32_t>(f)) {}  // NOLINT: a flag is a set of one
  constexpr bool has(Flag f) const { return (bits & static_cast<uint32_t>(f)) != 0; }
  constexpr Flags& operator|=(Flags other) {
    bits |= other.bits;
    return *this;
  }
  friend constexpr Flags operator|(Flags a, Flags b) { return a |= b; }
  bool operator==(const Flags&) const = default;
};

template <typename T>
inline constexpr bool kIsFlags = false;
template <typename Flag>
inline constexpr bool kIsFlags<Flags<Flag>> = true;

// The flag enumerations (below), for operator| on two flags of one message.
template <typename T>
inline constexpr bool kIsFlag = false;
template <typename Flag>
requires kIsFlag<Flag>
constexpr Flags<Flag> operator|(Flag a, Flag b) { return Flags<Flag>(a) | Flags<Flag>(b); }

// ---- samples: one message per sample, the loop's critical path ----

enum class EncoderFlag : uint32_t {
  kValid = 1u << 0,
  kSaturated = 1u << 1,    // the count hit the device's range
  kDeviceError = 1u << 2,  // the device reported a fault for this sample
};
template <>
inline constexpr bool kIsFlag<EncoderFlag> = true;

// Encoder counts from the device (or the plant emulator), one per sample.
struct EncoderCounts {
  uint64_t k = 0;        // sample index
  int64_t stamp_ns = 0;  // see the file comment
  int64_t counts = 0;    // raw encoder counts
  Flags<EncoderFlag> flags;
  bool operator==(const EncoderCounts&) const = default;
};

enum class PositionFlag : uint32_t {
  kValid = 1u << 0,
};
template <>
inline constexpr bool kIsFlag<PositionFlag> = true;

// The stage position after scaling, offset and direction.
struct Position {
  uint64_t k = 0;
  int64_t stamp_ns = 0;
  double position_m = 0.0;
  Flags<PositionFlag> flags;
  bool operator==(const Position&) const = default;
};

enum class EffortFlag : uint32_t {
  kValid = 1u << 0,
  kResetFired = 1u << 1,  // the reset law fired at this sample
};
template <>
inline constexpr bool kIsFlag<EffortFlag> = true;

// The controller's output u_k, in the plant's input units (for the paper's stage: volts at the
// amplifier input).
struct ControlEffort {
  uint64_t k = 0;
  int64_t stamp_ns = 0;
  double effort = 0.0;  // plant input units
  Flags<EffortFlag> flags;
  bool operator==(const ControlEffort&) const = default;
};

enum class DriveFlag : uint32_t {
  kValid = 1u << 0,
  kSaturated = 1u << 1,     // |u| was clipped to the actuator's limit
  kSlewLimited = 1u << 2,   // the step was clipped to the slew rate
  kWatchdogSafe = 1u << 3,  // the actuator's safe value (no command in time)
  kStopSafe = 1u << 4,      // the safe value written at shutdown (with kWatchdogSafe)
};
template <>
inline constexpr bool kIsFlag<DriveFlag> = true;

// What the actuator output stage drives after limits and DAC quantisation.
struct DriveCommand {
  uint64_t k = 0;
  int64_t stamp_ns = 0;
  double command = 0.0;  // plant input units
  Flags<DriveFlag> flags;
  bool operator==(const DriveCommand&) const = default;
};

// An external reference for the controller.
struct Setpoint {
  uint64_t k = 0;
  int64_t stamp_ns = 0;
  double position_m = 0.0;
  double velocity_m_s = 0.0;
  double acceleration_m_s2 = 0.0;
  bool operator==(const Setpoint&) const = default;
};

// ---- telemetry ----

// A block of loop signals: samples k .. k + count - 1, all in metres except u.
struct LoopSignals {
  uint64_t k = 0;  // first sample of the block
  int64_t stamp_ns = 0;
  uint32_t count = 0;                              // samples in use, 1..kLoopBlockSamples
  std::array<double, kLoopBlockSamples> r{};       // reference, m
  std::array<double, kLoopBlockSamples> y{};       // measured position, m
  std::array<double, kLoopBlockSamples> n{};       // excitation added at the sensor, m
  std::array<double, kLoopBlockSamples> e{};       // error r - (y + n), m
  std::array<double, kLoopBlockSamples> u{};       // control effort, plant input units
  std::array<uint8_t, kLoopBlockSamples> reset{};  // 1: the reset fired at that sample
  bool operator==(const LoopSignals&) const = default;
};

// One identified frequency-response point.
struct FrequencyResponse {
  uint64_t k = 0;
  int64_t stamp_ns = 0;
  uint32_t plan_id = 0;
  uint32_t index = 0;  // line of the plan
  double frequency_hz = 0.0;
  double s_re = 0.0, s_im = 0.0;        // sensitivity S(j w)
  double t_re = 0.0, t_im = 0.0;        // complementary sensitivity T(j w)
  double l_re = 0.0, l_im = 0.0;        // open loop L = T / S
  double coherence = 0.0;               // of the T estimate, 0..1
  std::array<double, 3> harmonic_db{};  // harmonics 3, 5, 7 relative to the fundamental, dB
  bool operator==(const FrequencyResponse&) const = default;
};

// ---- configuration ----

enum class PlanKind : uint8_t {
  kNone = 0,
  kSteppedSine = 1,
  kSweptSine = 2,
  kMultisine = 3,
};
enum class SweepLaw : uint8_t {
  kLinear = 0,
  kLogarithmic = 1,
};

// An identification excitation the controller synthesises in the loop (n, added at the sensor).
struct ExcitationPlan {
  uint64_t k = 0;
  int64_t stamp_ns = 0;
  uint32_t plan_id = 0;
  PlanKind kind = PlanKind::kNone;
  uint64_t start_k = 0;  // first sample of the excitation
  double amplitude_m = 0.0;
  uint32_t lines = 0;  // stepped sine and multisine lines in use
  std::array<double, kMaxPlanLines> frequency_hz{};
  std::array<double, kMaxPlanLines> amplitude_scale{};  // of amplitude_m
  std::array<double, kMaxPlanLines> phase_rad{};
  uint32_t settle_cycles = 0;   // stepped sine: at least this many whole periods per line
  uint32_t measure_cycles = 0;  // stepped sine: at least this many per line
  // Stepped sine, line i (0: settle_cycles)
  std::array<uint32_t, kMaxPlanLines> line_settle_cycles{};
  // Stepped sine, line i (0: measure_cycles)
  std::array<uint32_t, kMaxPlanLines> line_measure_cycles{};
  double sweep_start_hz = 0.0;
  double sweep_end_hz = 0.0;
  double sweep_duration_s = 0.0;  // one sweep
  SweepLaw sweep_law = SweepLaw::kLinear;
  uint32_t periods = 0;          // multisine periods (sweeps) in total
  uint32_t discard_periods = 0;  // multisine periods (sweeps) dropped at the start
  uint64_t period_samples = 0;   // multisine period in samples
  bool operator==(const ExcitationPlan&) const = default;
};

enum class ConfigKind : uint8_t {
  kFractions = 1,       // new gamma and p for the loaded controller
  kControllerFile = 2,  // a whole controller file (document: its JSON)
  kReference = 3,       // a new reference (document: its map, as in the parameter file, in YAML)
};

// A live controller update, applied at sample k (or the first sample after it is ready).
struct ControllerConfig {
  uint64_t k = 0;  // sample to apply it at
  int64_t stamp_ns = 0;
  uint32_t config_id = 0;
  ConfigKind kind = ConfigKind::kFractions;
  double gamma = 0.0;    // kFractions: partial reset, 0..1
  double p = 0.0;        // kFractions: reset percentage, 0..1
  std::string document;  // kControllerFile, kReference; off the real-time path
  // Who sent it, for the run's log ("alice@stage, crest launch --update"): the operator's word,
  // which DDS-Security authenticates as the operator identity's (only it may write the topic).
  std::array<char, kNameLength> origin{};
  bool operator==(const ControllerConfig&) const = default;
};

enum class ConfigState : uint8_t {
  kAccepted = 1,  // applied at applied_at_k
  kRejected = 2,  // reason says why
};

// The controller's answer to a ControllerConfig.
struct ConfigStatus {
  uint64_t k = 0;
  int64_t stamp_ns = 0;
  uint32_t config_id = 0;
  ConfigState state = ConfigState::kRejected;
  uint64_t applied_at_k = 0;
  std::array<char, kReasonLength> reason{};
  bool operator==(const ConfigStatus&) const = default;
};

// ---- health ----

enum class ComponentState : uint8_t {
  kConfigured = 0,
  kReady = 1,
  kRunning = 2,
  kStopping = 3,
  kFinished = 4,
  kFailed = 5,
};

// Lower case, as crest monitor and the scope show it ("FAILED" stands out).
constexpr const char* ToString(ComponentState s) {
  switch (s) {
    case ComponentState::kConfigured:
      return "configured";
    case ComponentState::kReady:
      return "ready";
    case ComponentState::kRunning:
      return "running";
    case ComponentState::kStopping:
      return "stopping";
    case ComponentState::kFinished:
      return "finished";
    case ComponentState::kFailed:
      return "FAILED";
  }
  return "?";
}

// Health of one component, 10 times a second.
struct ComponentStatus {
  uint64_t k = 0;
  int64_t stamp_ns = 0;
  std::array<char, kNameLength> name{};  // the component's instance name
  ComponentState state = ComponentState::kConfigured;
  uint64_t samples = 0;
  uint64_t late = 0;
  uint64_t missed_deadlines = 0;
  uint64_t sequence_gaps = 0;
  uint64_t invalid_dropped = 0;
  uint64_t failed_writes = 0;   // samples the component's writers could not send
  uint64_t window_dropped = 0;  // sample index outside the stage clock's window [k - D, k]
  uint64_t bounds_dropped = 0;  // finite values beyond the topic's physical bounds
  uint64_t trips = 0;           // watchdog and supervisor trips (the stage latched safe)
  double rate_hz = 0.0;         // samples per second since the previous status
  double step_time_last_us = 0.0;
  double step_time_max_us = 0.0;
  std::array<char, kReasonLength> last_error{};
  // The deployment as the process's host has it (its digest), and entry `entry` of the `entries`
  // it is made of, one in turn per status (runtime/deployment_digest.hpp): a process whose peers
  // run another deployment refuses to start, naming what differs.
  std::array<uint8_t, kSealLength> deployment{};
  uint16_t entries = 0;
  uint16_t entry = 0;
  std::array<char, kReasonLength> entry_name{};
  std::array<uint8_t, kSealLength> entry_digest{};
  // Its process was started by its host's crest launch: the start waits for that launcher's
  // recorder (runtime/host.cpp, NotYet).
  bool launched = false;
  // Who said it: the first 16 bytes of an HMAC-SHA-256 of every other field, keyed by the run id
  // and the process that says it (runtime/status_seal.hpp): a status counts only from its process.
  std::array<uint8_t, kSealLength> seal{};
  bool operator==(const ComponentStatus&) const = default;
};

// Every message type, in one fixed order (the backends' type tags follow it).
enum class MessageType : uint8_t {
  kEncoderCounts,
  kPosition,
  kControlEffort,
  kDriveCommand,
  kSetpoint,
  kLoopSignals,
  kExcitationPlan,
  kFrequencyResponse,
  kControllerConfig,
  kConfigStatus,
  kComponentStatus,
};

// One value of every message type, in that order (for code that handles each type alike, such as
// the transport's round-trip tests).
using AllMessageTypes =
    std::tuple<EncoderCounts, Position, ControlEffort, DriveCommand, Setpoint, LoopSignals,
               ExcitationPlan, FrequencyResponse, ControllerConfig, ConfigStatus, ComponentStatus>;

// Copies a string into a fixed char array, truncating and always NUL-terminating.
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
