#pragma once
// The ranges crest accepts for the physical quantities of its files and options, in one place.
// A value outside is refused (InvalidSpec, exit 2) naming the value and where it came from; the
// bounds are far beyond any precision stage, there to stop a typo (1e12 s, 1e300 m) from running.

namespace crest {

inline constexpr double kMaxTravelM = 1.0;   // |position|, amplitudes of references and sines
inline constexpr double kMaxRunS = 86400.0;  // a run, a reference's times: at most a day
inline constexpr double kMaxSampleRateHz = 200000.0;
inline constexpr double kMaxFrequencyHz = 1e7;        // any frequency of an option
inline constexpr int kMaxDomainId = 232;              // DDS domain ids 0..232
inline constexpr double kMaxDrive = 1e6;              // a DAC's range, a stage's input range
inline constexpr int kMaxLatencyBudgetSamples = 256;  // a deployment's D
inline constexpr double kMinResolutionM = 1e-12;      // an encoder count: 1 pm ...
inline constexpr double kMaxResolutionM = 1e-2;       // ... to 1 cm

}  // namespace crest
