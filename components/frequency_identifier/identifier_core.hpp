#pragma once
// The frequency identifier's I/O-free core: the excitation plans it publishes (the controller
// synthesises them with crone::Excitation; crone/identification estimates from the record).

#include <cstdint>

#include "frequency_identifier/identifier_params.hpp"
#include "transport/messages.hpp"

namespace crest::components {

// The stepped-sine plan of an identifier: frequencies snapped to whole-sample periods (f = fs/P),
// back to back from start_s.
messages::ExcitationPlan SteppedSinePlan(const IdentifierParams& params, double sample_rate_hz,
                                         uint32_t plan_id);
// The multisine plan: period N = round(fs / lowest frequency) samples, every frequency snapped to
// its nearest bin k f0 (f0 = fs / N; duplicates merged), Schroeder phases -pi i (i + 1) / lines for
// a low crest factor, `periods` periods of which the first discard_periods settle. Throws
// InvalidSpec when the period would exceed 2^22 samples.
messages::ExcitationPlan MultisinePlan(const IdentifierParams& params, double sample_rate_hz,
                                       uint32_t plan_id);
// The swept-sine plan: from the lowest to the highest frequency in sweep_s, logarithmic or linear,
// `periods` sweeps back to back of which the first discard_periods settle.
messages::ExcitationPlan SweepPlan(const IdentifierParams& params, double sample_rate_hz,
                                   uint32_t plan_id);
// The plan of params.method.
messages::ExcitationPlan ExcitationPlanFor(const IdentifierParams& params, double sample_rate_hz,
                                           uint32_t plan_id);

}  // namespace crest::components
