#pragma once
// A synthetic measurement of a known plant, written as an analyser writes one: the columns crest
// design reads (hz, magnitude or magnitude_db, phase_deg, coherence), the phase wrapped into
// (-180, 180] deg.

#include <filesystem>

#include "crone/core/zpk.hpp"

namespace crest::test {

// The model's response (delay included) on `points` log-spaced frequencies from from_hz to to_hz,
// magnitude linear or in dB, coherence 0.99; returns file.
std::filesystem::path WriteMeasurement(const crone::Zpk& model, const std::filesystem::path& file,
                                       double from_hz, double to_hz, bool db = false,
                                       int points = 400);

}  // namespace crest::test
