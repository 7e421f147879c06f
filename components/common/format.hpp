#pragma once
// Numbers in messages: shortest form that keeps ten significant digits ("2", "0.5", "1.2e-05").

#include <cstdio>
#include <string>

namespace crest {

inline std::string FormatNumber(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", value);
  return buf;
}

// Fixed-point with `digits` decimals, for tables ("480.1").
inline std::string FormatFixed(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  return buf;
}

}  // namespace crest
