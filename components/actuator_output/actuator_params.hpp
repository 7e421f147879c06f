#pragma once
// The actuator output's parameters (components/actuator_output/README.md documents each key),
// loaded strictly from YAML.

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "io/driver_spec.hpp"

namespace crest::components {

struct ActuatorParams {
  std::string device = "sim";  // sim: drive command to the plant emulator over the bus
  // Or a driver library\'s device (devices/driver_plugin.hpp)
  std::optional<io::DriverSpec> driver{};
  double limit = 10.0;      // |command| <= limit, input units
  double slew_per_s = 1e9;  // rate limit, input units per second
  int dac_bits = 16;        // quantisation step 2 dac_range / 2^dac_bits; 0: none
  double dac_range = 10.0;
  double safe_value = 0.0;
  int watchdog_periods = 10;  // realtime: safe value after this many periods without a command
  // The supervisor: this many commands in a row at the limit (saturated) trip it: the safe value,
  // latched until the run ends; so do as many within any kSaturationWindowFactor times as many
  // commands (half of them at the limit, not in a row: a loop bouncing off its limit). The bound on
  // time at the drive limit, in commands. 0: never (a drive that lives at its limit has lost the
  // loop).
  int saturation_trip_periods = 2000;
};

// The window of the supervisor's second count, in multiples of saturation_trip_periods.
inline constexpr int kSaturationWindowFactor = 2;

// Throws InvalidSpec "file:line: key ..." for a bad, missing or unknown key.
ActuatorParams LoadActuatorParams(const std::filesystem::path& file);
// The drive limit of a deployment's actuator (its params: component -> file), 0 when it has none:
// what a live reference may ask of the stage (components::CheckReferenceDrive).
double DriveLimitOf(const std::map<std::string, std::filesystem::path>& params);

}  // namespace crest::components
