#pragma once
#include <type_traits>

namespace crest::test {
namespace detail {

template <typename V>
V FieldValue(uint64_t seed, int field, int index) {
  if constexpr (std::is_floating_point_v<V>) {
    return static_cast<V>(seed) * 0.5 + field * 1.25 + index * 0.001;
  } else if constexpr (std::is_same_v<V, char>) {
    return static_cast<char>('a' + (seed + static_cast<uint64_t>(field + index)) % 26);
  } else {
    return static_cast<V>(seed * 7 + static_cast<uint64_t>(field) * 3 + static_cast<uint64_t>(index));
  }
}

}  // namespace detail

#define CREST_FILL_S(type, name) m.name = detail::FieldValue<type>(seed, field++, 0);
#define CREST_FILL_A(type, name, size)                                                   \
  for (int i = 0; i < (size); ++i) m.name[i] = detail::FieldValue<type>(seed, field, i); \
  ++field;
#define CREST_FILL_STR(name) m.name = "{\"json\": " + std::to_string(seed) + "}";
#define CREST_FILL_MESSAGE(Name)                                              \
  template <>                                                                 \
  inline messages::Name FilledMessage<messages::Name>(uint64_t seed) {        \
    messages::Name m;                                                         \
    int field = 0;                                                            \
    CREST_FIELDS_##Name(CREST_FILL_S, CREST_FILL_A, CREST_FILL_STR)          \
    return m;                                                                 \
  }
CREST_MESSAGES(CREST_FILL_MESSAGE)
#undef CREST_FILL_MESSAGE
#undef CREST_FILL_S
#undef CREST_FILL_A
#undef CREST_FILL_STR

}  // namespace crest::test
