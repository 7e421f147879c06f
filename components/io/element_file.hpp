#pragma once
// Reset element files for `crest df`:
//
//   A: [[-78.54]]          # base system, lists of rows
//   B: [[78.54]]
//   C: [[0.984375]]
//   D: [[0.015625]]
//   gamma: 0.5             # or reset_matrix: [[0.5]]  (exactly one of the two)
//   p: 0.5                 # optional: the convex combination with the linear base (Sigma*_r)

#include <filesystem>

#include "crone/df/reset_system.hpp"

namespace crest::io {

// Throws InvalidSpec "file:line: key ..." for missing, unknown, non-finite or mismatched entries.
crone::ResetSystem LoadResetElement(const std::filesystem::path& path);
crone::ResetSystem ParseResetElement(const std::string& text, const std::string& name);

}  // namespace crest::io
