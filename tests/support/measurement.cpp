#include "support/measurement.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>

namespace crest::test {

std::filesystem::path WriteMeasurement(const crone::Zpk& model, const std::filesystem::path& file,
                                       double from_hz, double to_hz, bool db, int points) {
  std::ofstream out(file);
  out << "hz," << (db ? "magnitude_db" : "magnitude") << ",phase_deg,coherence\n"
      << std::setprecision(17);
  for (int i = 0; i < points; ++i) {
    const double hz = from_hz * std::pow(to_hz / from_hz, double(i) / (points - 1));
    const crone::Complex h = model.Evaluate(crone::HzToRadS(hz));
    out << hz << "," << (db ? 20 * std::log10(std::abs(h)) : std::abs(h)) << ","
        << crone::RadToDeg(std::arg(h)) << ",0.99\n";
  }
  return file;
}

}  // namespace crest::test
