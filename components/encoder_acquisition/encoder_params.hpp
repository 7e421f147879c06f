#pragma once
// The encoder acquisition's parameters (components/encoder_acquisition/README.md documents each
// key), loaded strictly from YAML.

#include <filesystem>
#include <optional>
#include <string>

#include "io/driver_spec.hpp"

namespace crest::components {

struct EncoderParams {
  std::string device = "sim";  // sim: counts from the plant emulator over the bus
  // Or a driver library's device (devices/driver_plugin.hpp)
  std::optional<io::DriverSpec> driver{};
  double resolution_m = 1e-8;
  double offset_m = 0.0;
  int direction = 1;  // +1 or -1
};

// Throws InvalidSpec "file:line: key ..." for a bad, missing or unknown key.
EncoderParams LoadEncoderParams(const std::filesystem::path& file);

}  // namespace crest::components
