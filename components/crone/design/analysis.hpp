#pragma once
// Open-loop analysis of a CRONE reset design with the describing function of its reset part.

#include <functional>
#include <optional>
#include <vector>

#include "crone/design/crone1.hpp"

namespace crest::crone {

// One frequency of a loop: its value and its continuous phase.
struct LoopPoint {
  Complex value;
  double phase_rad;
};
using LoopFunction = std::function<LoopPoint(double omega_rad_s)>;

// L(j omega) = Sigma_nr(j omega) N_r(omega) P(j omega), N_r the describing function of Sigma*_r.
// The phase is continuous: the phases of the three factors add.
LoopFunction OpenLoop(const CroneResetDesign& design, const Plant& plant, bool with_delay = true);

struct Margins {
  // All gain crossovers |L| = 1 found in the scanned band, ascending.
  std::vector<double> crossovers_rad_s;
  // The crossover with the smallest phase margin, and that margin (180 deg + arg L, wrapped into
  // (-180, 180]). Empty when |L| never crosses 1 in the band.
  std::optional<double> crossover_rad_s;
  std::optional<double> phase_margin_rad;
  // Upper gain margin: -20 log10 |L| at the phase crossovers (arg L = -180 deg mod 360) above the
  // crossover, the smallest one; empty when the phase never crosses there.
  std::optional<double> gain_margin_db;
  std::optional<double> phase_crossover_rad_s;
  // Lower gain margin (conditional stability): 20 log10 |L| at the phase crossovers below the
  // crossover, the smallest one; how much the gain may drop.
  std::optional<double> lower_gain_margin_db;
};

// Scans [omega_min, omega_max] on a log grid (points_per_decade) and refines every crossing by
// bisection to 1e-12 relative.
Margins ComputeMargins(const LoopFunction& loop, double omega_min_rad_s, double omega_max_rad_s,
                       int points_per_decade = 200);

// The band ComputeMargins uses for a design: three decades below the crossover to a hundred times
// the lag corner frequency.
std::pair<double, double> AnalysisBand(const Crone1Spec& spec);
// The same, inside the measured band when the plant is measured data (no loop is known outside
// it).
std::pair<double, double> AnalysisBand(const Crone1Spec& spec, const Plant& plant);

// Gain advantage of a reset loop over a reference (linear) loop at omega, in dB, signed so that
// positive is better: above the design crossover lower gain is better (noise attenuation), below
// it higher gain is better (tracking, disturbance rejection).
double GainAdvantageDb(const LoopFunction& loop, const LoopFunction& reference, double omega_rad_s,
                       double crossover_rad_s);

// A design with the figures a control engineer reads off it: its margins on the plant with delay,
// and the same for the linear CRONE reference (same spec and strategy, p = 1).
struct DesignAnalysis {
  CroneResetDesign linear_reference;
  Margins margins;
  Margins linear_margins;
  std::pair<double, double> band_rad_s;  // where the margins were looked for
  bool measured_band = false;            // the band was cut to the plant's measured data
};
DesignAnalysis AnalyzeDesign(const CroneResetDesign& design, const Plant& plant);

}  // namespace crest::crone
