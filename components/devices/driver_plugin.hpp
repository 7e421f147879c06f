#pragma once
// Hardware drivers as shared libraries. A lab builds its encoder and DAC drivers against an
// installed crest (find_package(crest), target crest::devices) into a library that a parameter
// file names:
//
//   driver: { library: /opt/lab/lib/libstage_io.so, name: stage_encoder, options: { ... } }
//
// and an unmodified crest loads it when the component is configured (and crest launch when it
// checks the deployment). The library exports two C functions, which CREST_DRIVER_PLUGIN defines:
//
//   crest_driver_abi_version()  the kDriverAbiVersion it was built with
//   crest_register_drivers(r)   adds its devices by name to r
//
//   void RegisterStage(crest::components::DriverRegistrar& r) {
//     r.AddEncoder("stage_encoder", [](crest::io::StrictMap& options) { ... });
//     r.AddActuator("stage_dac", [](crest::io::StrictMap& options) { ... });
//   }
//   CREST_DRIVER_PLUGIN(RegisterStage)
//
// A library built for another ABI version is refused, naming both versions: the device interfaces
// (devices/encoder_device.hpp, devices/actuator_device.hpp) are C++ classes, so the library must be
// built against the crest that loads it (same compiler and standard library, as Debian's are).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "devices/actuator_device.hpp"
#include "devices/encoder_device.hpp"

namespace crest::components {

// Bumped whenever the device interfaces, DriverRegistrar or the factories' signatures change.
inline constexpr uint32_t kDriverAbiVersion = 2;  // 2: clocked DACs (ActuatorDevice::Clocked)

class DriverRegistrar {
 public:
  virtual ~DriverRegistrar() = default;
  virtual void AddEncoder(const std::string& name, EncoderDeviceFactory factory) = 0;
  virtual void AddActuator(const std::string& name, ActuatorDeviceFactory factory) = 0;
};

// Loads a driver library once per process (later calls return at once) and registers its devices.
// Throws InvalidSpec naming the library: it cannot be opened (the loader's message), it is not a
// crest driver library (no crest_driver_abi_version), or it was built for another ABI version.
// Returns the device names it registered.
std::vector<std::string> LoadDriverLibrary(const std::filesystem::path& library);

}  // namespace crest::components

#define CREST_DRIVER_PLUGIN(register_function)                                            \
  extern "C" __attribute__((visibility("default"))) uint32_t crest_driver_abi_version() { \
    return ::crest::components::kDriverAbiVersion;                                        \
  }                                                                                       \
  extern "C" __attribute__((visibility("default"))) void crest_register_drivers(          \
      ::crest::components::DriverRegistrar& registrar) {                                  \
    register_function(registrar);                                                         \
  }
