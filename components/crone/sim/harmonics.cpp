#include "crone/sim/harmonics.hpp"

#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {

Complex SineAmplitude(std::span<const double> x, int cycles, int harmonic) {
  if (x.empty() || cycles < 1 || harmonic < 1) {
    std::ostringstream msg;
    msg << "harmonic extraction needs samples, cycles >= 1 and harmonic >= 1 (got " << x.size()
        << " samples, " << cycles << " cycles, harmonic " << harmonic << ")";
    throw InvalidSpec(msg.str());
  }
  const double n = static_cast<double>(x.size());
  // The phase index k·cycles·harmonic is reduced modulo N in integers, so that long records keep
  // full precision in the angle.
  const size_t period = x.size();
  Complex sum(0.0, 0.0);
  for (size_t k = 0; k < x.size(); ++k) {
    const size_t index = (k * static_cast<size_t>(cycles) * static_cast<size_t>(harmonic)) % period;
    sum += x[k] * std::polar(1.0, -kTwoPi * static_cast<double>(index) / n);
  }
  return Complex(0.0, 2.0) * sum / n;
}

}  // namespace crest::crone
