#pragma once
// Where encoder_acquisition gets its counts: a device backend chosen in its parameter file, either
// by name (device: sim, or a device a linked-in driver registered) or from a driver library
// (driver: { library, name, options }, see devices/driver_plugin.hpp). crest builds one in: sim,
// which reads the plant emulator's encoder_counts over the bus.
//
// Threads (runtime/component.hpp): Open, Ready, BindTrigger, OwnsClock, Start and counters on the
// host thread; Read on the trigger thread (the thread that calls the bound step). counters may run
// while Read does.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "encoder_acquisition/encoder_params.hpp"
#include "io/strict_yaml.hpp"
#include "runtime/component.hpp"

namespace crest::components {

// One reading of the encoder.
struct EncoderSample {
  uint64_t k = 0;  // sample index (lockstep: the emulator's; realtime: the device's own count)
  int64_t stamp_ns = 0;  // when it was latched (CLOCK_MONOTONIC for hardware; virtual time for sim)
  int64_t counts = 0;    // raw counts, before resolution, offset and direction
  messages::Flags<messages::EncoderFlag> flags;  // kValid when the reading can be trusted
};

class EncoderDevice {
 public:
  virtual ~EncoderDevice() = default;
  // Off the real-time path: open the hardware (sim: subscribe to encoder_counts). Throws
  // InvalidSpec naming the parameter that is wrong.
  virtual void Open(runtime::ComponentContext& ctx, const EncoderParams& params) = 0;
  // True once readings can flow (sim: the emulator's writer has matched).
  virtual bool Ready() = 0;
  // Calls step whenever a new reading is waiting (sim: the bus's data callback; a driver: its
  // interrupt thread or sample clock). An empty function unbinds; after it returns step is not
  // called any more.
  virtual void BindTrigger(std::function<void()> step) = 0;
  // A device with its own sample clock (the stage's encoder) owns the run's clock: the component is
  // then the deployment's clock owner, and Start is called once every component of the deployment
  // (and the launcher) is ready, after every trigger is bound. sim: the emulator owns the clock.
  virtual bool OwnsClock() const { return false; }
  virtual void Start() {}
  // The next reading in order, if one is waiting. Real-time: noexcept, no allocation, no blocking.
  virtual bool Read(EncoderSample& out) noexcept = 0;
  // The device's own counts of trouble (gaps, invalid readings), merged into the component's
  // status.
  virtual runtime::Counters counters() const { return {}; }
};

// Makes a device from its options (an empty map for a device named with device:); the factory
// reads the options it knows, and any other key is an error naming file and line.
using EncoderDeviceFactory = std::function<std::unique_ptr<EncoderDevice>(io::StrictMap& options)>;

// The device the parameters name (loading params.driver's library first, once per process); throws
// InvalidSpec naming the file, the device and the known ones.
std::unique_ptr<EncoderDevice> CreateEncoderDevice(const EncoderParams& params,
                                                   const std::filesystem::path& file);
// Adds (or replaces) a device name: call it before the component is configured (a driver library
// does it from its registration function, an executable that links a driver from its main).
void RegisterEncoderDevice(const std::string& name, EncoderDeviceFactory factory);
std::vector<std::string> EncoderDeviceNames();

}  // namespace crest::components
