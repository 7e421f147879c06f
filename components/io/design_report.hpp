#pragma once
// The JSON description of a design that `crest design --json` prints and `--out` writes.

#include <nlohmann/json.hpp>
#include <vector>

#include "crone/design/analysis.hpp"
#include "crone/sim/loop_as_run.hpp"
#include "io/design_config.hpp"

namespace crest::io {

// Margins in Hz, deg and dB; absent margins are null.
nlohmann::json MarginsToJson(const crone::Margins& margins);

// The design: orders, phase lead, C0, both parts as zero-pole-gain models, and its margins:
// "open_loop" those of the loop as it runs (crone::SampledLoop: the sections as run, the hold, the
// latency budget and the plant's delay, searched up to Nyquist; the describing-function form when
// it resets), "open_loop_continuous" the paper's (the continuous controller on the plant with its
// own delay), each also for the linear reference (p = 1); "loop_as_run" says what the sampled loop
// holds. eval_hz adds an "eval" list of {hz, nonreset, reset_df, open_loop, open_loop_as_run,
// gain_advantage_db}.
nlohmann::json DesignToJson(const DesignConfig& config, const crone::CroneResetDesign& design,
                            const crone::SampledDesignAnalysis& analysis,
                            const std::vector<double>& eval_hz);

}  // namespace crest::io
