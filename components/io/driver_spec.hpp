#pragma once
// A hardware driver named in a parameter file, loaded from a shared library:
//
//   driver:
//     library: /opt/lab/lib/libstage_io.so   # relative paths: to the parameter file's folder
//     name: stage_encoder                     # the device the library registers
//     options: { port: /dev/ttyS0 }           # read strictly by the driver's factory
//
// devices/driver_plugin.hpp says what such a library exports.

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <optional>
#include <string>

#include "io/strict_yaml.hpp"

namespace crest::io {

struct DriverSpec {
  std::filesystem::path library;
  std::string name;
  YAML::Node options;        // a map (empty when not given)
  std::string options_path;  // "driver.options", for messages
  Source source;             // the parameter file

  // The options as a strict map: a key the driver does not read is an error naming file and line.
  StrictMap Options() const { return StrictMap(options, options_path, source); }
};

// The driver map of m, if it has one; relative library paths are taken from file's folder.
// Throws InvalidSpec "file:line: driver.x ..." for a missing or malformed key.
std::optional<DriverSpec> ReadDriverSpec(StrictMap& m, const std::filesystem::path& file);

// A component's device: `device: NAME` (*device keeps its default when neither is given) or
// `driver: {...}` (then *device is the driver's name and the spec is returned), not both.
std::optional<DriverSpec> ReadDevice(StrictMap& m, const std::filesystem::path& file,
                                     std::string* device);

}  // namespace crest::io
