#include "crest/cli.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "common/errors.hpp"
#include "common/format.hpp"

namespace crest::cli {

int Guard(const std::string& command, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InvalidSpec& e) {
    std::cerr << "crest " << command << ": " << e.what() << "\n";
    return kBadInput;
  } catch (const NotCertified& e) {
    std::cerr << "crest " << command << ": " << e.what() << "\n";
    return kNotCertified;
  } catch (const BadData& e) {
    std::cerr << "crest " << command << ": " << e.what() << "\n";
    return kNotCertified;
  } catch (const std::exception& e) {
    std::cerr << "crest " << command << ": error: " << e.what() << "\n";
    return kFailure;
  }
}

namespace {

CLI::Validator RangeCheck(double lo, double hi, bool open_low) {
  const std::string range =
      (open_low ? "(" : "[") + FormatNumber(lo) + ", " + FormatNumber(hi) + "]";
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return text + " is not a number";
        if (!std::isfinite(v)) return text + " is not a finite number";
        if (v < lo || v > hi || (open_low && v == lo)) return text + " is outside " + range;
        return "";
      },
      range);
}

}  // namespace

CLI::Validator Within(double lo, double hi) { return RangeCheck(lo, hi, false); }
CLI::Validator Positive(double hi) { return RangeCheck(0.0, hi, true); }

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

void CheckFrequencies(const std::vector<double>& hz, const std::string& option) {
  for (double f : hz) {
    if (!std::isfinite(f) || f <= 0.0) {
      throw InvalidSpec(option + " = " + FormatNumber(f) + " must be a positive frequency in Hz");
    }
  }
}

}  // namespace crest::cli
