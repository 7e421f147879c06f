#pragma once
// Template definitions for strict_yaml.hpp.

#include "common/errors.hpp"

namespace crest::io {

template <typename F>
auto WithSource(const Source& source, F&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const InvalidSpec& e) {
    const std::string what = e.what();
    // Already located (a nested loader did it): pass through.
    if (what.rfind(source.name + ":", 0) == 0) throw;
    throw InvalidSpec(e.key(), source.Locate(e.key(), what));
  }
}

}  // namespace crest::io
