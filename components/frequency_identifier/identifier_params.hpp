#pragma once
// The frequency identifier's parameters (components/frequency_identifier/README.md documents each
// key), loaded strictly from YAML.

#include <filesystem>
#include <string>
#include <vector>

namespace crest::components {

struct IdentifierParams {
  std::string method = "stepped";
  std::vector<double> frequencies_hz{10, 20, 50, 100, 200, 500, 1000};
  double amplitude_m = 1e-7;
  // Stepped sine and multisine: line i's amplitude is amplitude_m * amplitude_scales[i], each in
  // (0, 1]; empty: every line at amplitude_m (crest identify --amplitude-m auto sets them).
  std::vector<double> amplitude_scales;
  int settle_cycles = 10;   // per line at least this many whole periods, discarded
  int measure_cycles = 10;  // and measured
  double base_hz = 0.0;     // stepped: > 0 for a linear grid, lines whole multiples of it
  double settle_s = 0.0;    // and at least this long (s), in whole periods
  double measure_s = 0.0;
  int periods = 6;          // multisine: periods in all; sweep: sweeps in all
  int discard_periods = 2;  // multisine, sweep: the first ones, to settle
  double sweep_s = 120.0;   // sweep: one sweep from the lowest to the highest frequency
  bool sweep_log = true;    // sweep: logarithmic (else linear) in frequency
  double start_s = 0.05;
  // The actuator's limit: a drive within 5 % of it (crone::Overdrive) stops the excitation and
  // fails the identifier, naming the line; 0: not watched (crest identify sets it).
  double drive_limit = 0.0;
  std::string output = "identifier_raw.csv";
};

// Throws InvalidSpec "file:line: key ..." for a bad, missing or unknown key.
IdentifierParams LoadIdentifierParams(const std::filesystem::path& file);
// An identifier parameter file that LoadIdentifierParams reads back to the same values (17 digits).
std::string IdentifierParamsYaml(const IdentifierParams& params);

}  // namespace crest::components
