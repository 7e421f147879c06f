#pragma once
// The JSON description of a design that `crest design --json` prints and `--out` writes.

#include <nlohmann/json.hpp>
#include <vector>

#include "crone/design/analysis.hpp"
#include "io/design_config.hpp"

namespace crest::io {

// Margins in Hz, deg and dB; absent margins are null.
nlohmann::json MarginsToJson(const crone::Margins& margins);

// The design: orders, phase lead, C0, both parts as zero-pole-gain models, the open loop on the
// plant with delay (DF-based) and its linear reference. eval_hz adds an "eval" list of
// {hz, nonreset, reset_df, open_loop, gain_advantage_db}.
nlohmann::json DesignToJson(const DesignConfig& config, const crone::CroneResetDesign& design,
                            const crone::DesignAnalysis& analysis,
                            const std::vector<double>& eval_hz);

}  // namespace crest::io
