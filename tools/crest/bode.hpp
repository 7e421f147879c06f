#pragma once
// Open-loop Bode figures of designs: linear reference against reset (DF), like the paper's Fig.
// bode.

#include <string>
#include <vector>

#include "crone/design/analysis.hpp"
#include "plot/plot.hpp"

namespace crest::cli {

struct LabelledDesign {
  std::string label;
  const crone::CroneResetDesign* design;
};

// Magnitude (dB) and phase (deg, drawn in [-360, 0]) of L = Sigma_nr N_r P, on the plant with or
// without its delay, from f_min_hz to f_max_hz.
plot::Figure OpenLoopBode(const std::string& title, const crone::Plant& plant,
                          const std::vector<LabelledDesign>& designs, double f_min_hz,
                          double f_max_hz, bool with_delay = true);

}  // namespace crest::cli
