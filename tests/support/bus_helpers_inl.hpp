#pragma once
#include <type_traits>

#include "transport/wire_fields.hpp"

namespace crest::test {
namespace detail {

template <typename V>
V FieldValue(uint64_t seed, int field, int index) {
  if constexpr (std::is_floating_point_v<V>) {
    return static_cast<V>(seed) * 0.5 + field * 1.25 + index * 0.001;
  } else if constexpr (std::is_same_v<V, char>) {
    return static_cast<char>('a' + (seed + static_cast<uint64_t>(field + index)) % 26);
  } else {
    return static_cast<V>(seed * 7 + static_cast<uint64_t>(field) * 3 +
                          static_cast<uint64_t>(index));
  }
}

template <typename V>
void Fill(V& v, uint64_t seed, int field) {
  if constexpr (std::is_enum_v<V>) {
    v = static_cast<V>(FieldValue<std::underlying_type_t<V>>(seed, field, 0));
  } else if constexpr (messages::kIsFlags<V>) {
    v.bits = FieldValue<uint32_t>(seed, field, 0);
  } else {
    v = FieldValue<V>(seed, field, 0);
  }
}
template <typename V, size_t N>
void Fill(std::array<V, N>& a, uint64_t seed, int field) {
  for (size_t i = 0; i < N; ++i) a[i] = FieldValue<V>(seed, field, static_cast<int>(i));
  if constexpr (std::is_same_v<V, char>) a.back() = '\0';  // a text field: NUL-terminated
}
inline void Fill(std::string& s, uint64_t seed, int /*field*/) {
  s = "{\"json\": " + std::to_string(seed) + "}";
}

}  // namespace detail

// Every field from transport/wire_fields.hpp's list, which the build checks is complete.
#define CREST_FILL_FIELD(name) detail::Fill(m.name, seed, field++);
#define CREST_FILL_MESSAGE(Name)                                       \
  template <>                                                          \
  inline messages::Name FilledMessage<messages::Name>(uint64_t seed) { \
    messages::Name m;                                                  \
    int field = 0;                                                     \
    CREST_WIRE_FIELDS_##Name(CREST_FILL_FIELD) return m;               \
  }
CREST_WIRE_MESSAGES(CREST_FILL_MESSAGE)
#undef CREST_FILL_MESSAGE
#undef CREST_FILL_FIELD

}  // namespace crest::test
