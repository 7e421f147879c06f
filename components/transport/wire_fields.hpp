#pragma once
// For the transport's own use (the backends and Validate): the fields of every message of
// transport/messages.hpp, listed once by name, in the order of idl/crest.idl. A backend expands a
// list into its field-by-field conversion (and checks each field's type against its generated
// type); a static_assert below checks that each list names every field of its struct, so a field
// added to messages.hpp and forgotten here fails the build instead of silently staying at zero.
//
// WireValue and FromWireValue map the plain types onto the generated ones: an enumeration to its
// underlying integer, Flags to its uint32 bits, everything else unchanged.

#include <cstddef>
#include <type_traits>
#include <utility>

#include "transport/messages.hpp"

// The lists are laid out by hand: clang-format 14 does not reach a fixed point on them.
// clang-format off
#define CREST_WIRE_FIELDS_EncoderCounts(X) X(k) X(stamp_ns) X(counts) X(flags)
#define CREST_WIRE_FIELDS_Position(X) X(k) X(stamp_ns) X(position_m) X(flags)
#define CREST_WIRE_FIELDS_ControlEffort(X) X(k) X(stamp_ns) X(effort) X(flags)
#define CREST_WIRE_FIELDS_DriveCommand(X) X(k) X(stamp_ns) X(command) X(flags)
#define CREST_WIRE_FIELDS_Setpoint(X) \
  X(k) X(stamp_ns) X(position_m) X(velocity_m_s) X(acceleration_m_s2)
#define CREST_WIRE_FIELDS_LoopSignals(X) \
  X(k) X(stamp_ns) X(count) X(r) X(y) X(n) X(e) X(u) X(reset)
#define CREST_WIRE_FIELDS_ExcitationPlan(X) \
  X(k) X(stamp_ns) X(plan_id) X(kind) X(start_k) X(amplitude_m) X(lines) \
  X(frequency_hz) X(amplitude_scale) X(phase_rad) \
  X(settle_cycles) X(measure_cycles) X(line_settle_cycles) X(line_measure_cycles) \
  X(sweep_start_hz) X(sweep_end_hz) X(sweep_duration_s) X(sweep_law) \
  X(periods) X(discard_periods) X(period_samples)
#define CREST_WIRE_FIELDS_FrequencyResponse(X) \
  X(k) X(stamp_ns) X(plan_id) X(index) X(frequency_hz) \
  X(s_re) X(s_im) X(t_re) X(t_im) X(l_re) X(l_im) X(coherence) X(harmonic_db)
#define CREST_WIRE_FIELDS_ControllerConfig(X) \
  X(k) X(stamp_ns) X(config_id) X(kind) X(gamma) X(p) X(document) X(origin)
#define CREST_WIRE_FIELDS_ConfigStatus(X) \
  X(k) X(stamp_ns) X(config_id) X(state) X(applied_at_k) X(reason)
#define CREST_WIRE_FIELDS_ComponentStatus(X) \
  X(k) X(stamp_ns) X(name) X(state) X(samples) X(late) X(missed_deadlines) X(sequence_gaps) \
  X(invalid_dropped) X(failed_writes) X(window_dropped) X(bounds_dropped) X(trips) X(rate_hz) X(step_time_last_us) X(step_time_max_us) \
  X(last_error) X(deployment) X(entries) X(entry) X(entry_name) X(entry_digest) X(launched) X(seal)

// Every message type, in the order of messages::MessageType.
#define CREST_WIRE_MESSAGES(X) \
  X(EncoderCounts) X(Position) X(ControlEffort) X(DriveCommand) X(Setpoint) X(LoopSignals) \
  X(ExcitationPlan) X(FrequencyResponse) X(ControllerConfig) X(ConfigStatus) X(ComponentStatus)
// clang-format on

namespace crest::transport::wire {

template <typename T>
constexpr auto WireValue(const T& v) {
  if constexpr (std::is_enum_v<T>) {
    return static_cast<std::underlying_type_t<T>>(v);
  } else if constexpr (messages::kIsFlags<T>) {
    return v.bits;
  } else {
    return v;
  }
}
template <typename T>
using WireType = std::decay_t<decltype(WireValue(std::declval<T>()))>;

template <typename T, typename W>
void FromWireValue(const W& w, T& v) {
  if constexpr (std::is_enum_v<T>) {
    v = static_cast<T>(w);
  } else if constexpr (messages::kIsFlags<T>) {
    v.bits = w;
  } else {
    v = w;
  }
}

// The number of fields of an aggregate: the most initialisers T{...} takes (each member, arrays
// and structs included, is initialised whole from one AnyField).
struct AnyField {
  template <typename T>
  constexpr operator T() const noexcept;  // NOLINT: declared for unevaluated use only
};
template <typename T, size_t... I>
constexpr bool TakesInitialisers(std::index_sequence<I...>) {
  return requires { T{(void(I), AnyField{})...}; };
}
template <typename T, size_t N = 0>
constexpr size_t AggregateArity() {
  if constexpr (TakesInitialisers<T>(std::make_index_sequence<N + 1>{})) {
    return AggregateArity<T, N + 1>();
  } else {
    return N;
  }
}

#define CREST_WIRE_COUNT_FIELD(name) +1
#define CREST_WIRE_CHECK_COMPLETE(Name)                                                       \
  static_assert(                                                                              \
      AggregateArity<messages::Name>() == 0 CREST_WIRE_FIELDS_##Name(CREST_WIRE_COUNT_FIELD), \
      "transport/wire_fields.hpp must list every field of messages::" #Name);
CREST_WIRE_MESSAGES(CREST_WIRE_CHECK_COMPLETE)
#undef CREST_WIRE_CHECK_COMPLETE
#undef CREST_WIRE_COUNT_FIELD

}  // namespace crest::transport::wire
