#pragma once
// Where actuator_output sends its drive command: a device backend chosen in its parameter file,
// either by name (device: sim, or a device a linked-in driver registered) or from a driver library
// (driver: { library, name, options }, see devices/driver_plugin.hpp). crest builds one in: sim,
// which publishes drive_command to the plant emulator over the bus.
//
// Threads (runtime/component.hpp): Open, Ready and counters on the host thread. Write is called
// from the component's Step (the trigger thread) and, in realtime, from its watchdog Tick (the
// rate-loop thread) and from SafeStop (the host thread, after the others have stopped). Never two
// at a time: the actuator orders Step's writes against the watchdog's (so that no command lands
// after a trip's safe value), and SafeStop runs after both have stopped.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "actuator_output/actuator_params.hpp"
#include "io/strict_yaml.hpp"
#include "runtime/component.hpp"

namespace crest::components {

// One drive command, after limits, slew rate and DAC quantisation.
struct DriveSample {
  uint64_t k = 0;        // the sample it answers
  int64_t stamp_ns = 0;  // the stamp of the position it was computed from
  double command = 0.0;  // input units (the DAC's value)
  // kValid, kSaturated, kSlewLimited, kWatchdogSafe, kStopSafe.
  messages::Flags<messages::DriveFlag> flags;
};

class ActuatorDevice {
 public:
  virtual ~ActuatorDevice() = default;
  // Off the real-time path: open the hardware (sim: create the drive_command publisher). Throws
  // InvalidSpec naming the parameter that is wrong.
  virtual void Open(runtime::ComponentContext& ctx, const ActuatorParams& params) = 0;
  // True once commands can be delivered (sim: the emulator's reader has matched).
  virtual bool Ready() = 0;
  // Sends one command. Real-time: noexcept, no allocation; false when the device refused it
  // (counted as a failed write). The safe value at shutdown comes through here too, flagged
  // DriveFlag::kWatchdogSafe: a driver must apply it even when nothing else follows.
  virtual bool Write(const DriveSample& d) noexcept = 0;
  virtual runtime::Counters counters() const { return {}; }
};

using ActuatorDeviceFactory =
    std::function<std::unique_ptr<ActuatorDevice>(io::StrictMap& options)>;

// As CreateEncoderDevice.
std::unique_ptr<ActuatorDevice> CreateActuatorDevice(const ActuatorParams& params,
                                                     const std::filesystem::path& file);
void RegisterActuatorDevice(const std::string& name, ActuatorDeviceFactory factory);
std::vector<std::string> ActuatorDeviceNames();

}  // namespace crest::components
