#pragma once
// Numbers in messages: shortest form that keeps ten significant digits ("2", "0.5", "1.2e-05").

#include <charconv>
#include <cstdio>
#include <string>
#include <vector>

namespace crest {

// "a, b, c" (or with another separator).
inline std::string Joined(const std::vector<std::string>& items,
                          const std::string& separator = ", ") {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

inline std::string FormatNumber(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", value);
  return buf;
}

// The shortest text that reads back as exactly this double ("2e-06", "0.0002", "0.1"): for values
// a program reads again (a live update's document, a parameter echoed into a file).
inline std::string FormatExact(double value) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}

// Fixed-point with `digits` decimals, for tables ("480.1").
inline std::string FormatFixed(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  return buf;
}

}  // namespace crest
