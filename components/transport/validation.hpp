#pragma once
// Nothing read from the wire is trusted. Validate checks one received message: every physical value
// finite, counts within capacity, text fields NUL-terminated, enumerations in range. It returns
// nullptr when the message is valid and otherwise a static description of the first problem; the
// subscriber drops invalid messages and counts them.

#include "transport/messages.hpp"

namespace crest::transport {

// The largest controller file accepted in a ControllerConfig, in bytes.
inline constexpr size_t kMaxControllerJsonBytes = 1 << 20;

const char* Validate(const messages::EncoderCounts& m) noexcept;
const char* Validate(const messages::Position& m) noexcept;
const char* Validate(const messages::ControlEffort& m) noexcept;
const char* Validate(const messages::DriveCommand& m) noexcept;
const char* Validate(const messages::Setpoint& m) noexcept;
const char* Validate(const messages::LoopSignals& m) noexcept;
const char* Validate(const messages::ExcitationPlan& m) noexcept;
const char* Validate(const messages::FrequencyResponse& m) noexcept;
const char* Validate(const messages::ControllerConfig& m) noexcept;
const char* Validate(const messages::ConfigStatus& m) noexcept;
const char* Validate(const messages::ComponentStatus& m) noexcept;

}  // namespace crest::transport
