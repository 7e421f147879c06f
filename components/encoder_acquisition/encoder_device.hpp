#pragma once
// Where encoder_acquisition gets its counts: a device backend chosen by name in its parameter file
// (device: sim). crest builds one in: sim, which reads the plant emulator's encoder_counts over
// the bus. A hardware driver implements EncoderDevice and registers a name; README.md says how.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "encoder_acquisition/encoder_params.hpp"
#include "runtime/component.hpp"

namespace crest::components {

// One reading of the encoder.
struct EncoderSample {
  uint64_t k = 0;          // sample index (lockstep: the emulator's; realtime: the device's own count)
  int64_t stamp_ns = 0;    // when it was latched (CLOCK_MONOTONIC for hardware; virtual time for sim)
  int64_t counts = 0;      // raw counts, before resolution, offset and direction
  messages::Flags<messages::EncoderFlag> flags;  // kValid when the reading can be trusted
};

class EncoderDevice {
 public:
  virtual ~EncoderDevice() = default;
  // Off the real-time path: open the hardware (sim: subscribe to encoder_counts). Throws
  // InvalidSpec naming the parameter that is wrong.
  virtual void Open(runtime::ComponentContext& ctx, const components::EncoderParams& params) = 0;
  // True once readings can flow (sim: the emulator's writer has matched).
  virtual bool Ready() = 0;
  // Calls step whenever a new reading is waiting (sim: the bus's data callback; a driver: its
  // interrupt thread or sample clock). An empty function unbinds; after it returns step is not
  // called any more.
  virtual void BindTrigger(std::function<void()> step) = 0;
  // The next reading in order, if one is waiting. Real-time: noexcept, no allocation, no blocking.
  virtual bool Read(EncoderSample& out) noexcept = 0;
  // The device's own counts of trouble (gaps, invalid readings), merged into the component's status.
  virtual runtime::Counters counters() const { return {}; }
};

using EncoderDeviceFactory = std::function<std::unique_ptr<EncoderDevice>()>;

// Makes the device named in the parameter file; throws InvalidSpec listing the known names.
std::unique_ptr<EncoderDevice> CreateEncoderDevice(const std::string& name);
// Adds (or replaces) a device name: call it before the component is configured, e.g. from the main
// of an executable that links a driver.
void RegisterEncoderDevice(const std::string& name, EncoderDeviceFactory factory);
std::vector<std::string> EncoderDeviceNames();

}  // namespace crest::components
