#include "crest/cli.hpp"

#include <cmath>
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
  } catch (const std::exception& e) {
    std::cerr << "crest " << command << ": error: " << e.what() << "\n";
    return kFailure;
  }
}

void CheckFrequencies(const std::vector<double>& hz, const std::string& option) {
  for (double f : hz) {
    if (!std::isfinite(f) || f <= 0.0) {
      throw InvalidSpec(option + " = " + FormatNumber(f) + " must be a positive frequency in Hz");
    }
  }
}

}  // namespace crest::cli
