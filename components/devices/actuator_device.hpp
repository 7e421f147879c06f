#pragma once
// Where actuator_output sends its drive command: a device backend chosen in its parameter file,
// either by name (device: sim, or a device a linked-in driver registered) or from a driver library
// (driver: { library, name, options }, see devices/driver_plugin.hpp). crest builds one in: sim,
// which publishes drive_command to the plant emulator over the bus.
//
// Two kinds of device:
// - one that puts each command out as it arrives (sim, a driver of a DAC without a sample clock):
//   Write carries every command;
// - a DAC updated on the stage's own sample clock (a DAQ card's output strobe, the clock the
//   encoder latches on), Clocked() true: realtime only. The device calls the function bound with
//   BindClock once per tick s of that clock, from its clock's thread, and puts out what it returns
//   for the tick: crest binds each command to its tick there (logical execution time,
//   latency_budget_samples D; devices/stage_output.hpp): the command computed from sample s - D,
//   the value before when that one has not come (a deadline miss, counted and recorded), and the
//   safe value from a watchdog or supervisor trip, or deadline_periods misses in a row, on (flagged
//   DriveFlag::kWatchdogSafe). Write then carries only the safe value at the stop.
//
// Threads (runtime/component.hpp): Open, Ready, Clocked, BindClock and counters on the host thread.
// Write is called from the component's Step (the trigger thread) and, in realtime, from its
// watchdog Tick (the rate-loop thread) and from SafeStop (the host thread, after the others have
// stopped). Never two at a time: the actuator orders Step's writes against the watchdog's (so that
// no command lands after a trip's safe value), and SafeStop runs after both have stopped. A clocked
// device's Write comes only from SafeStop, which may run while its clock still ticks.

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
  // A DAC on the stage's sample clock (above). Its tick s must be the index the encoder gives the
  // reading latched at that same clock edge (EncoderSample::k): one stage, one clock.
  virtual bool Clocked() const { return false; }
  // Called once, before the run starts; the device calls tick(s, late_ns) once per tick of its
  // clock, s = 0, 1, 2, ... (late_ns: how late its thread serves the tick, for the record), and
  // puts out the returned command over s -> s + 1. tick is noexcept and allocation-free.
  using ClockTick = std::function<DriveSample(uint64_t s, int64_t late_ns)>;
  virtual void BindClock(ClockTick tick) { (void)tick; }
  virtual runtime::Counters counters() const { return {}; }
};

using ActuatorDeviceFactory =
    std::function<std::unique_ptr<ActuatorDevice>(io::StrictMap& options)>;

// As CreateEncoderDevice.
std::unique_ptr<ActuatorDevice> CreateActuatorDevice(const ActuatorParams& params,
                                                     const std::filesystem::path& file);
// A clocked device outside realtime mode: InvalidSpec naming the file and the device.
void CheckClockedMode(const ActuatorDevice& device, const ActuatorParams& params, bool realtime,
                      const std::filesystem::path& file);
void RegisterActuatorDevice(const std::string& name, ActuatorDeviceFactory factory);
std::vector<std::string> ActuatorDeviceNames();

}  // namespace crest::components
