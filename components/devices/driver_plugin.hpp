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
//     r.CheckOptions("stage_encoder", [](crest::io::StrictMap& options) { ... });  // optional
//   }
//   CREST_DRIVER_PLUGIN(RegisterStage)
//
// Options are checked before any process starts (crest launch, simulate and identify, through
// CheckDriverOptions): by the device's CheckOptions entry when it has one, else by its factory,
// whose device is then dropped unopened. Either reads every option it knows (Number, Integer,
// String, ... throw naming file:line and key for a bad value); any key left unread is an error
// naming file:line and key. So a factory only reads options and allocates: the hardware is opened
// in Open, on the component's host thread.
//
// Threads: a driver that needs its own (a sample clock, an acquisition thread) makes them with
// ctx.realtime_threads().Start(name, body) (runtime/priority.hpp), keeping the RealtimeThreads
// from Open for Start if it likes: they run at the deployment's realtime priority and on its CPU
// set, as the rate loop does. A thread the driver makes itself runs at normal priority, below every
// DDS thread of a realtime deployment, and trips the stage's watchdog on a busy host.
//
// A library built for another ABI version is refused, naming both versions: the device interfaces
// (devices/encoder_device.hpp, devices/actuator_device.hpp) are C++ classes, so the library must be
// built against the crest that loads it (same compiler and standard library, as Debian's are).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "devices/actuator_device.hpp"
#include "devices/encoder_device.hpp"
#include "io/driver_spec.hpp"

namespace crest::components {

// Bumped whenever the device interfaces, DriverRegistrar or the factories' signatures change.
// 2: clocked DACs (ActuatorDevice::Clocked); 3: DriverRegistrar::CheckOptions.
inline constexpr uint32_t kDriverAbiVersion = 3;

// Reads a device's options as its factory would and throws InvalidSpec for a bad one, without
// making the device (see the top of this file).
using DriverOptionsCheck = std::function<void(io::StrictMap& options)>;

class DriverRegistrar {
 public:
  virtual ~DriverRegistrar() = default;
  virtual void AddEncoder(const std::string& name, EncoderDeviceFactory factory) = 0;
  virtual void AddActuator(const std::string& name, ActuatorDeviceFactory factory) = 0;
  // The check of a device's options (one added above), run before any process starts.
  virtual void CheckOptions(const std::string& name, DriverOptionsCheck check) = 0;
};

// Loads a driver library once per process (later calls return at once) and registers its devices.
// Throws InvalidSpec naming the library: it cannot be opened (the loader's message), it is not a
// crest driver library (no crest_driver_abi_version), or it was built for another ABI version.
// Returns the device names it registered.
std::vector<std::string> LoadDriverLibrary(const std::filesystem::path& library);

// A driver's options checked as the component will read them (its library loaded first): its
// CheckOptions entry, else its factory (the device dropped unopened), then no key left unread.
// Throws InvalidSpec "file:line: ... driver.options.KEY ...". encoder: an encoder's driver (else
// an actuator's).
void CheckDriverOptions(const io::DriverSpec& driver, bool encoder);

}  // namespace crest::components

#define CREST_DRIVER_PLUGIN(register_function)                                            \
  extern "C" __attribute__((visibility("default"))) uint32_t crest_driver_abi_version() { \
    return ::crest::components::kDriverAbiVersion;                                        \
  }                                                                                       \
  extern "C" __attribute__((visibility("default"))) void crest_register_drivers(          \
      ::crest::components::DriverRegistrar& registrar) {                                  \
    register_function(registrar);                                                         \
  }
