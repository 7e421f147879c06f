#pragma once
// The loop as it runs, in the frequency domain: the one model every margin and prediction crest
// prints is computed from (crest design, stability, identify, the run report and the scope), so
// that no two of them can disagree about the loop.
//
//   L(w) = Sigma_nr,d(z) R_d(z) * N_r(w) / R(j w) * P_d(z),   z = exp(j w T)
//
// - Sigma_nr,d(z) R_d(z): the controller's sections as run (crone::LinearResponse: Tustin per
//   section, with the file's prewarp), the reset element without its resets;
// - N_r(w) / R(j w): the describing function of Sigma*_r over its continuous linear base R, the
// gain
//   and phase the resets add (Guo 2009), applied to the sampled base. This is the describing
//   function of the continuous reset element carried over to the sampled one ("sampled base, DF
//   ratio"): exact for a linear controller (p = 1, gamma = 1 or no reset part, where the ratio is
//   1), an approximation for a reset controller whose element resets only at sample instants;
// - P_d(z): a plant model discretised exactly for the zero-order hold with its delay
//   (crone::DiscretePlant::FrequencyResponse, the plant emulator's own model), the latency budget
//   included when the plant's delay includes it (design::LoopAsDeployed, a controller file's
//   basis); measured data are taken as they are: crest identify's plant.csv is P = L / C, the hold
//   and the sampling already in it.
//
// The phase is continuous (what margins need): the continuous loop's phase (Zpk::PhaseRad) plus the
// wrapped departure of each sampled factor from its continuous counterpart, the hold's -w T / 2
// taken out first. Each departure stays well inside +-180 deg below Nyquist for the controllers and
// plants crest designs (first-order reset bases, plants that roll off).

#include <memory>
#include <utility>

#include "crone/design/analysis.hpp"
#include "crone/sim/discrete_controller.hpp"
#include "crone/sim/discrete_plant.hpp"

namespace crest::crone {

class SampledLoop {
 public:
  // nonreset: the controller's continuous Sigma_nr (the phase reference of its sections); plant:
  // the loop's plant with its delay (the latency budget included). Throws InvalidSpec for a plant
  // model that is not strictly proper (the hold needs one) or a controller without a sample rate.
  SampledLoop(const DiscreteController& controller, const Zpk& nonreset, const Plant& plant);

  LoopPoint operator()(double omega_rad_s) const;
  // The controller alone as run: its value and continuous phase (sections and DF ratio).
  LoopPoint Controller(double omega_rad_s) const;
  // The plant as the controller sees it: the held, sampled model with its delay (measured data as
  // they are).
  Complex PlantResponse(double omega_rad_s) const;
  // A copyable LoopFunction holding this loop (for ComputeMargins and the figures).
  LoopFunction AsFunction() const;

  double sample_rate_hz() const { return controller_.sample_rate_hz; }
  double nyquist_rad_s() const { return kPi * controller_.sample_rate_hz; }
  // True when the reset part makes N_r / R differ from 1 (the prediction is then the DF form).
  bool resets() const { return resets_; }

 private:
  DiscreteController controller_;
  Zpk nonreset_;
  Plant plant_;
  std::shared_ptr<const DiscretePlant> discrete_plant_;  // empty for measured data
  ResetSystem reset_;                                    // Sigma*_r, for its describing function
  bool resets_ = false;
};

// The band margins of the loop as run are looked for in: AnalysisBand's (inside measured data) with
// its top at Nyquist (just below it: at Nyquist itself the sampled loop is real).
std::pair<double, double> SampledAnalysisBand(const Crone1Spec& spec, const Plant& plant,
                                              double sample_rate_hz);
// The same for a loop without a spec: from omega_min to just below Nyquist.
double BelowNyquistRadS(double sample_rate_hz);

// A design's margins as it runs, beside the paper's continuous ones: the design's controller and
// its linear reference (p = 1) discretised at sample_rate_hz (prewarp as given), around the
// deployed plant (its delay including the latency budget, design::LoopAsDeployed). continuous:
// AnalyzeDesign of the same design on the plant without the budget (the paper's figures).
struct SampledDesignAnalysis {
  DesignAnalysis continuous;
  Margins margins;                 // the reset design as run (its DF form when it resets)
  Margins linear_margins;          // the linear reference (p = 1) as run
  LoopFunction loop, linear_loop;  // the two sampled loops (SampledLoop::AsFunction)
  bool resets = false;             // the design's loop is the DF form (SampledLoop::resets)
  std::pair<double, double> band_rad_s;
  double sample_rate_hz = 0.0;
  int latency_budget_samples = 0;
  double loop_delay_s = 0.0;  // the deployed plant's delay: the plant's own plus D / fs
};
SampledDesignAnalysis AnalyzeSampledDesign(const CroneResetDesign& design, const Plant& plant,
                                           const Plant& deployed_plant, double sample_rate_hz,
                                           std::optional<double> prewarp_hz,
                                           int latency_budget_samples);

}  // namespace crest::crone
