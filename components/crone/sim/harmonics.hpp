#pragma once
// Harmonic extraction from sampled signals: exact DFT bins on records of whole periods.

#include <span>

#include "crone/core/types.hpp"

namespace crest::crone {

// The complex amplitude H of harmonic `harmonic` of a record x that spans exactly `cycles` whole
// periods of the fundamental, in the sine convention of the describing function:
//   x_k ~ |H| sin(harmonic * theta_k + arg H),  theta_k = 2 pi cycles k / N,
//   H = (2j/N) sum_k x_k exp(-j harmonic theta_k).
// The record must not be empty; cycles >= 1.
Complex SineAmplitude(std::span<const double> x, int cycles, int harmonic);

}  // namespace crest::crone
