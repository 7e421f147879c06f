#pragma once
// The plant emulator's parameters (components/plant_emulator/README.md documents each key), a plain
// struct with defaults loaded strictly from YAML: unknown keys are errors naming file, line and
// key.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "crone/core/zpk.hpp"

namespace crest::components {

struct Resonance {
  double frequency_hz = 0.0;
  double damping = 0.0;
};

struct Disturbance {
  double bias = 0.0;       // constant force at the plant input, input units
  double amplitude = 0.0;  // sinusoidal part, input units
  double frequency_hz = 0.0;
};

struct EmulatorParams {
  crone::Zpk plant;                    // with its delay
  double encoder_resolution_m = 1e-8;  // the paper's Renishaw RLE10: 10 nm
  double initial_position_m = 0.0;
  double sensor_noise_m = 0.0;  // std of white noise on the position before quantisation
  Disturbance disturbance;
  // Extra lightly damped modes, w^2/(s^2 + 2 zeta w s + w^2) each.
  std::vector<Resonance> resonances;
  // The stage against the model the controller and its feedforward were made from: its gain times
  // gain_scale and, for a plant gain / (m s^2 + c s + k), its mass m times mass_scale (a heavier
  // payload). 1 and 1: the model is exact.
  double gain_scale = 1.0;
  double mass_scale = 1.0;
  uint64_t seed = 1;
  // The stage's input range, plant input units: a drive command beyond it is not a command this
  // stage can be given (it is dropped and counted, never clamped). The actuator's limit must be
  // within it.
  double drive_range = 10.0;
  // What the stage is driven with once its watchdog has tripped or the run stops (the actuator's
  // safe value must be the same).
  double safe_drive = 0.0;
};

// Throws InvalidSpec "file:line: key ..." for a bad, missing or unknown key.
EmulatorParams LoadEmulatorParams(const std::filesystem::path& file);

}  // namespace crest::components
