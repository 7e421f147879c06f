#pragma once
// The paper's section VI studies as data (crest experiment): the study config, the parameter files
// of each run, and the figures of merit computed from a run's record.
//
//   stage: ../local.yaml              # deploy file: the encoder, actuator and emulator parameters
//   design: ../designs/paper_table1.yaml         # the controller design; gamma, p set per run
//   emulator: ../params/studies/plant_emulator.yaml   # optional: replaces the stage's emulator
//   gamma: 0.5
//   tracking:
//     p: [1, 0.75, 0.5, 0.25, 0]
//     scan: { amplitude_m: .., velocity_m_s: .., acceleration_m_s2: .., jerk_m_s3: ..,
//             snap_m_s4: .., cycles: 2, dwell_s: 0.05 }
//     feedforward: { from: plant }    # as in the controller's parameter file
//     tail_s: 0.05                    # recorded after the scan ends
//   noise:
//     p: [1, 0]                       # the first is the reference the others are compared with
//     freq_hz: [300, 400, 500, 600, 700, 800, 900, 1000]
//     amplitude_m: 2.0e-6
//     settle_s: 0.5                   # discarded before each measurement
//     duration_s: 5                   # measured
//     grid_hz: 10                     # the sines sit on multiples of this (exact frequencies)
//
// Paths are relative to the study file. Every key is checked when the file is loaded; an error
// names the file, the line and the key.

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "studies/in_process_loop.hpp"

namespace crest::studies {

using components::FeedforwardParams;
using components::ReferenceParams;

struct TrackingStudy {
  std::vector<double> p{1.0, 0.75, 0.5, 0.25, 0.0};
  ReferenceParams scan;  // kind scan
  bool feedforward = true;
  bool feedforward_from_plant = true;
  FeedforwardParams feedforward_manual;         // from: manual
  std::optional<double> feedforward_advance_s;  // from: plant, when given
  double tail_s = 0.05;
};

struct NoiseStudy {
  std::vector<double> p{1.0, 0.0};
  std::vector<double> freq_hz{300, 400, 500, 600, 700, 800, 900, 1000};
  double amplitude_m = 2e-6;
  double settle_s = 0.5;
  double duration_s = 5.0;
  double grid_hz = 10.0;
};

struct StudyConfig {
  std::filesystem::path file;
  std::filesystem::path stage;   // deploy file
  std::filesystem::path design;  // design config
  std::optional<std::filesystem::path> emulator;
  double gamma = 0.5;
  double sample_rate_hz = 0.0;  // the design's (= the stage's, checked)
  TrackingStudy tracking;
  NoiseStudy noise;
};

// Throws InvalidSpec "file:line: key ..." for a bad, missing or unknown key.
StudyConfig LoadStudyConfig(const std::filesystem::path& file);

// Checks values given on the command line (option names the flag): p and gamma in [0, 1],
// frequencies positive, below Nyquist and on the noise grid, amplitude and durations positive.
void CheckStudy(const StudyConfig& study, const std::string& origin);

// The reset_controller parameter file of one run: the study's design with gamma and p, and for
// tracking the scan and its feedforward, for noise no reference and the identifier's excitation.
std::string TrackingControllerYaml(const StudyConfig& study, double p);
std::string NoiseControllerYaml(const StudyConfig& study, double p);
// The identifier of one noise run: one sine of the study's amplitude at f on the grid, settle_s
// then duration_s, from start_s 0.
IdentifierParams NoiseIdentifier(const StudyConfig& study, double f_hz);
// The samples a tracking run records: the scan and the tail.
uint64_t TrackingSamples(const StudyConfig& study);

struct TrackingFigures {
  uint64_t samples = 0;
  double rms_error_m = 0.0;  // of r - y over the run
  double max_error_m = 0.0;
  double max_abs_u = 0.0;
  uint64_t resets = 0;
};
TrackingFigures TrackingFiguresOf(std::span<const LoopSample> record);

// The average power of the measured output y over samples [first_k, first_k + count) of a record
// (m^2): the paper's noise response figure.
double OutputPower(std::span<const LoopSample> record, uint64_t first_k, uint64_t count);
// 10 log10(reference / other): positive when other is smaller.
double PowerReductionDb(double reference_power, double other_power);

}  // namespace crest::studies
