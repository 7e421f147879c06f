#pragma once
// crest identify as a library: measures S, T and L = T/S of the loop with an excitation added at
// the sensor, as the paper's identification diagram, through a deploy file's components (crest
// launch with an identifier parameter file written to the output folder), in lockstep or on the
// wall clock, or, for a design config or with in_process, in this process on crest simulate's
// loop. In lockstep both give the same numbers to the bit. Through a deployment the plant comes
// from the stage's own record (crone::EstimatePlantFromStage: y over the drive the stage applied),
// so plant.csv is written for a resetting controller too. Writes identification.csv,
// identification.json and identification.svg (measured points against the describing-function
// prediction of the controller file), and, under a linear controller, plant.csv: P = T/(C S) with
// coherence, which crest design reads as plant: { frequency_data: plant.csv }.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "crone/design/analysis.hpp"
#include "crone/identification/estimators.hpp"

namespace crest::experiments {

// Option names are crest identify's (--f-min-hz ...): errors name them.
struct IdentifyRequest {
  std::string file;                // deploy file or design config
  std::string method = "stepped";  // stepped, multisine or sweep
  double f_min_hz = 1.0;
  double f_max_hz = 2500.0;
  int points = 20;
  double amplitude_m = 1e-7;
  // --amplitude-m auto: each line's amplitude from a pre-scan at amplitude_m (two periods a line,
  // written to out/prescan): enough encoder counts and DAC steps (kAutoCounts), the drive within
  // half the actuator's limit and y within a tenth of the supervisor's travel.
  bool amplitude_auto = false;
  int cycles = 4;
  double settle_s = 0.3;
  int periods = 6;
  int discard_periods = 2;
  double sweep_s = 30.0;
  std::string preset;  // "paper" or empty
  std::string estimator = "dft";
  std::string grid = "log";
  bool png = false;
  double start_s = -1.0;  // default: after the deployment's reference burst, else 0
  bool in_process = false;
  std::string bus;
  int domain = -1;
  std::filesystem::path out = "identification";
  bool force = false;                             // overwrite an earlier distributed run in out
  bool launch_progress = false;                   // crest launch's progress line (distributed runs)
  std::function<void(double fraction)> progress;  // in-process runs, when set
};

struct IdentifyOutcome {
  nlohmann::json summary;  // identification.json
  std::vector<crone::SteppedSinePoint> points;
  crone::LoopMargins margins;
  // The margins the controller file predicts for the loop as it runs
  // (studies::PredictedSampledLoop) over the band of the lines: empty without a prediction (no
  // plant in the file).
  std::optional<crone::Margins> predicted_margins;
  size_t dropped = 0;  // lines that failed crone::AssessLine (left out of plant.csv)
};

// Throws InvalidSpec, naming the option, for an excitation the loop cannot take (a line at or
// above Nyquist, a control effort past the actuator's limit, lines that share a bin, a grid too
// sparse to read a margin off) before anything is injected.
IdentifyOutcome Identify(IdentifyRequest request);

}  // namespace crest::experiments
