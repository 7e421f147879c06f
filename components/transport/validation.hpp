#pragma once
// Nothing read from the wire is trusted. Validate checks one received message: every physical value
// finite, counts within capacity, text fields NUL-terminated, enumerations in range. It returns
// nullptr when the message is valid and otherwise a static description of the first problem; the
// subscriber drops invalid messages and counts them.

#include "transport/messages.hpp"

namespace crest::transport {

// The largest controller file accepted in a ControllerConfig, in bytes.
inline constexpr size_t kMaxControllerJsonBytes = 1 << 20;

#define CREST_DECLARE_VALIDATE(Name) const char* Validate(const messages::Name& m) noexcept;
CREST_MESSAGES(CREST_DECLARE_VALIDATE)
#undef CREST_DECLARE_VALIDATE

}  // namespace crest::transport
