#pragma once
// Parameters of the five components, as plain structs with defaults, loaded strictly from YAML
// (unknown keys are errors naming file, line and key). The component classes and crest simulate
// load them with the same functions, so a parameter file means the same thing everywhere.
// Units are in the names; components/<name>/README.md documents each key.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "crone/core/zpk.hpp"
#include "io/controller_file.hpp"
#include "io/design_config.hpp"

namespace crest::loop {

struct Resonance {
  double frequency_hz = 0.0;
  double damping = 0.0;
};

struct Disturbance {
  double bias = 0.0;          // constant force at the plant input, input units
  double amplitude = 0.0;     // sinusoidal part, input units
  double frequency_hz = 0.0;
};

struct EmulatorParams {
  crone::Zpk plant;                       // with its delay
  double encoder_resolution_m = 1e-8;     // the paper's Renishaw RLE10: 10 nm
  double initial_position_m = 0.0;
  double sensor_noise_m = 0.0;            // std of white noise on the position before quantisation
  Disturbance disturbance;
  std::vector<Resonance> resonances;      // extra lightly damped modes, w^2/(s^2 + 2 zeta w s + w^2) each
  // The stage against the model the controller and its feedforward were made from: its gain times
  // gain_scale and, for a plant gain / (m s^2 + c s + k), its mass m times mass_scale (a heavier
  // payload). 1 and 1: the model is exact.
  double gain_scale = 1.0;
  double mass_scale = 1.0;
  uint64_t seed = 1;
};

struct EncoderParams {
  std::string device = "sim";  // sim: counts from the plant emulator over the bus
  double resolution_m = 1e-8;
  double offset_m = 0.0;
  int direction = 1;           // +1 or -1
};

enum class ReferenceKind { kNone, kConstant, kStep, kSine, kScan };
struct ReferenceParams {
  ReferenceKind kind = ReferenceKind::kNone;
  double position_m = 0.0;     // constant
  double amplitude_m = 0.0;    // step, sine
  double at_s = 0.0;           // step time
  double frequency_hz = 0.0;   // sine
  double duration_s = 0.0;     // step, sine: the reference returns to 0 after this long (0: never)
  // scan: a fourth-order triangular scan 0 -> amplitude_m -> 0, `cycles` times (loop/trajectory.hpp)
  int cycles = 1;
  double velocity_m_s = 0.0, acceleration_m_s2 = 0.0, jerk_m_s3 = 0.0, snap_m_s4 = 0.0;
  double dwell_s = 0.0;
};

// Second-order feedforward of the reference (Lambrechts et al. 2005): for a plant
// gain / (mass s^2 + damping s + stiffness) with an input delay, u_ff = (mass a + damping v +
// stiffness x) / gain of the scan at t + advance_s + T/2 (the delay, and half a sample for the hold).
struct FeedforwardParams {
  bool enabled = false;
  double mass = 0.0, damping = 0.0, stiffness = 0.0, gain = 1.0;
  double advance_s = 0.0;
};

struct ControllerParams {
  io::ControllerFile controller;           // from controller.file, or designed from controller.design
  std::string controller_source;           // the file it came from, for messages
  ReferenceParams reference;
  FeedforwardParams feedforward;
  bool feedback = true;                    // false: u is the feedforward alone (commissioning, tests)
  bool excitation_from_identifier = false; // wait for an excitation plan before the run starts
  int loop_signals_block = 100;
  bool allow_uncertified = false;
};

struct ActuatorParams {
  std::string device = "sim";   // sim: drive command to the plant emulator over the bus
  double limit = 10.0;          // |command| <= limit, input units
  double slew_per_s = 1e9;      // rate limit, input units per second
  int dac_bits = 16;            // quantisation step 2 dac_range / 2^dac_bits; 0: none
  double dac_range = 10.0;
  double safe_value = 0.0;
  int watchdog_periods = 10;    // realtime: safe value after this many periods without a command
};

struct IdentifierParams {
  std::string method = "stepped";
  std::vector<double> frequencies_hz{10, 20, 50, 100, 200, 500, 1000};
  double amplitude_m = 1e-7;
  int settle_cycles = 10;        // per line at least this many whole periods, discarded
  int measure_cycles = 10;       // and measured
  double base_hz = 0.0;          // stepped: > 0 for a linear grid, lines whole multiples of it
  double settle_s = 0.0;         // and at least this long (s), in whole periods
  double measure_s = 0.0;
  int periods = 6;               // multisine: periods in all; sweep: sweeps in all
  int discard_periods = 2;       // multisine, sweep: the first ones, to settle
  double sweep_s = 120.0;        // sweep: one sweep from the lowest to the highest frequency
  bool sweep_log = true;         // sweep: logarithmic (else linear) in frequency
  double start_s = 0.05;
  std::string output = "identifier_raw.csv";
};

// The reference and feedforward maps of a controller parameter file, read from an open map (the
// study configs of crest experiment embed them). The caller finishes the map.
ReferenceParams ReadReference(io::StrictMap& reference, double sample_rate_hz, const std::string& default_kind = "none");
FeedforwardParams ReadFeedforward(io::StrictMap& feedforward, const io::ControllerFile& controller);

// A path written in a parameter file: relative ones are relative to that file's folder.
std::filesystem::path PathRelativeTo(const std::filesystem::path& file, const std::string& path);

// Each throws InvalidSpec "file:line: key ..." for a bad, missing or unknown key. sample_rate_hz is
// the deployment's.
EmulatorParams LoadEmulatorParams(const std::filesystem::path& file);
EncoderParams LoadEncoderParams(const std::filesystem::path& file);
ControllerParams LoadControllerParams(const std::filesystem::path& file, double sample_rate_hz);
ActuatorParams LoadActuatorParams(const std::filesystem::path& file);
IdentifierParams LoadIdentifierParams(const std::filesystem::path& file);
// An identifier parameter file that LoadIdentifierParams reads back to the same values (17 digits).
std::string IdentifierParamsYaml(const IdentifierParams& params);

}  // namespace crest::loop
