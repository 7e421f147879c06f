#pragma once
// Identification of a whole loop in this process, and the loops it is compared against: the
// discrete linear loop of a setup and the describing-function prediction of a controller file.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "crone/design/analysis.hpp"
#include "crone/identification/estimators.hpp"
#include "crone/sim/loop_as_run.hpp"
#include "io/controller_file.hpp"
#include "studies/in_process_loop.hpp"

namespace crest::studies {

using crone::PlanLine;
using crone::SteppedSinePoint;

// Throws InvalidSpec naming the file and the key.
std::vector<PlanLine> ReadPlan(const std::filesystem::path& file);

// The loop of a setup as a linear discrete system, L(z) = C(z) P(z) at z = exp(j omega T): the
// controller's crone::LinearResponse, the emulator's plant discretisation with its delay
// (DiscretePlant::FrequencyResponse), the latency budget's z^-D and the encoder's scale and
// direction; the quantisation of
// encoder and DAC, the actuator's limits and the resets are left out. For p = 1 with a fine encoder
// and no DAC quantisation this is exactly the loop crest simulates (S = 1/(1+L), T = L/(1+L)).
std::function<crone::Complex(double omega_rad_s)> DiscreteLinearLoop(const LoopSetup& setup);

// How a refusal of CheckExcitation names the excitation's settings and what was not done: crest
// identify's options ("--amplitude-m", "... nothing was injected"), or a deployment's identifier
// file and keys ("frequency_identifier.yaml:3: amplitude_m", "... nothing was started").
struct ExcitationNames {
  std::string amplitude = "--amplitude-m";
  std::string frequencies = "--f-max-hz";
  std::string outcome = "; nothing was injected";
};

// Refuses, before anything is injected or started, an excitation the loop cannot take: a line at
// or above Nyquist, one whose control effort |C S| A would pass the actuator's limit or whose stage
// motion |T| A (with the reference's amplitude) the supervisor's travel, multisine lines that share
// a bin. (The loop as a linear system: for a reset loop its base, which the resets change by a few
// dB.) crest identify and crest launch (a deployment's identifier) both check with it.
void CheckExcitation(const LoopSetup& setup, const IdentifierParams& p,
                     const ExcitationNames& names = {});
// CheckExcitation's first part, which needs no model of the loop: every line below Nyquist.
void CheckLinesBelowNyquist(const IdentifierParams& p, double sample_rate_hz,
                            const ExcitationNames& names = {});

// A stepped-sine identification run in this process: the loop of setup (as crest simulate runs
// it) with the excitation of params, every line estimated.
struct Identification {
  messages::ExcitationPlan plan{};
  std::vector<PlanLine> lines;
  std::vector<SteppedSinePoint> points;
  uint64_t samples = 0;       // the run, from sample 0 to the end of the last line
  double excitation_s = 0.0;  // from the first line's start to the last line's end
};
// Throws InvalidSpec for a plan the controller cannot synthesise (a line at or above Nyquist).
// progress, when given, gets the fraction of the run simulated, now and then.
Identification IdentifyInProcess(LoopSetup setup, const IdentifierParams& params,
                                 bool welch = false,
                                 const std::function<void(double)>& progress = {});

// The loop a controller file predicts, as it runs (crone::SampledLoop): its sections, the
// zero-order hold, the latency budget and the plant's delay (its basis's plant, which includes the
// budget), the resets by the describing function of Sigma*_r over its base. A measured plant is
// known over its data only: outside them, and above Nyquist, the prediction is NaN (not
// predicted). Throws InvalidSpec when the file carries no certification basis (no plant to predict
// with).
crone::SampledLoop PredictedSampledLoop(const io::ControllerFile& file);
std::function<crone::Complex(double omega_rad_s)> PredictedLoop(const io::ControllerFile& file);

// The margins of that loop searched over [lo, hi] rad/s, narrowed to a measured plant's data and to
// below Nyquist, with the form of the prediction ("loop as run, describing function of the resets"
// or "loop as run, linear (exact)"): what crest identify and the live scope print beside what they
// measure. None without a basis or when nothing of the band is left.
struct PredictedMargins {
  crone::Margins margins;
  std::string form;
};
std::optional<PredictedMargins> PredictMargins(const io::ControllerFile& file, double lo_rad_s,
                                               double hi_rad_s);
// The same as JSON (io::MarginsToJson and "form"), null for none.
nlohmann::json PredictedMarginsJson(const std::optional<PredictedMargins>& predicted);

}  // namespace crest::studies
