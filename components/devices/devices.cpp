// The device registries of encoder_acquisition and actuator_output, their built-in sim devices
// (the plant emulator's topics), and the loader of driver libraries.
#include <dlfcn.h>

#include <map>
#include <mutex>

#include "common/errors.hpp"
#include "common/version.hpp"
#include "devices/driver_plugin.hpp"
#include "runtime/device_registry.hpp"

namespace crest::components {
namespace {

// The plant emulator's counts over the bus.
class SimEncoder : public EncoderDevice {
 public:
  void Open(runtime::ComponentContext& ctx, const EncoderParams&) override {
    counts_ = ctx.Subscribe<messages::EncoderCounts>(topics::kEncoderCounts);
    expected_writers_ = ctx.ExpectedWriters(topics::kEncoderCounts);
  }
  bool Ready() override { return counts_.matched_writers() >= expected_writers_; }
  void BindTrigger(std::function<void()> step) override {
    counts_.SetDataCallback(std::move(step));
  }
  bool Read(EncoderSample& out) noexcept override {
    messages::EncoderCounts c;
    if (counts_.Take(c) != transport::ReadStatus::kNew) return false;
    out = {c.k, c.stamp_ns, c.counts, c.flags};
    return true;
  }
  runtime::Counters counters() const override {
    runtime::Counters c;
    const auto s = counts_.stats();
    c.sequence_gaps = s.sequence_gaps;
    c.invalid_dropped = s.invalid_dropped + s.regressions_dropped;
    c.window_dropped += s.window_dropped;
    c.invalid_dropped += s.foreign_dropped;  // not the deployment's writers
    c.missed_deadlines = s.deadline_missed;
    return c;
  }

 private:
  transport::Subscriber<messages::EncoderCounts> counts_;
  int expected_writers_ = 0;
};

// drive_command to the plant emulator over the bus.
class SimActuator : public ActuatorDevice {
 public:
  void Open(runtime::ComponentContext& ctx, const ActuatorParams&) override {
    drive_ = ctx.Publish<messages::DriveCommand>(topics::kDriveCommand);
    expected_readers_ = ctx.ExpectedReaders(topics::kDriveCommand);
  }
  bool Ready() override { return drive_.matched_readers() >= expected_readers_; }
  bool Write(const DriveSample& d) noexcept override {
    messages::DriveCommand m;
    m.k = d.k;
    m.stamp_ns = d.stamp_ns;
    m.command = d.command;
    m.flags = d.flags;
    return drive_.Write(m);
  }

 private:
  runtime::RoutedPublisher<messages::DriveCommand> drive_;
  int expected_readers_ = 0;
};

runtime::DeviceRegistry<EncoderDevice>& Encoders() {
  static runtime::DeviceRegistry<EncoderDevice> r(
      "encoder device", {{"sim", [](io::StrictMap&) { return std::make_unique<SimEncoder>(); }}});
  return r;
}
runtime::DeviceRegistry<ActuatorDevice>& Actuators() {
  static runtime::DeviceRegistry<ActuatorDevice> r(
      "actuator device", {{"sim", [](io::StrictMap&) { return std::make_unique<SimActuator>(); }}});
  return r;
}

// The drivers' options checks, by device name.
std::map<std::string, DriverOptionsCheck>& OptionChecks() {
  static std::map<std::string, DriverOptionsCheck> checks;
  return checks;
}
std::mutex& OptionChecksMutex() {
  static std::mutex mutex;
  return mutex;
}

class Registrar : public DriverRegistrar {
 public:
  void CheckOptions(const std::string& name, DriverOptionsCheck check) override {
    std::lock_guard<std::mutex> lock(OptionChecksMutex());
    OptionChecks()[name] = std::move(check);
  }
  void AddEncoder(const std::string& name, EncoderDeviceFactory factory) override {
    Encoders().Register(name, std::move(factory));
    names.push_back(name);
  }
  void AddActuator(const std::string& name, ActuatorDeviceFactory factory) override {
    Actuators().Register(name, std::move(factory));
    names.push_back(name);
  }
  std::vector<std::string> names;
};

// The device of a parameter file: its driver's, after loading the library, or the named one.
template <typename Device, typename Params>
std::unique_ptr<Device> Create(runtime::DeviceRegistry<Device>& registry, const Params& params,
                               const std::filesystem::path& file) {
  if (params.driver) {
    LoadDriverLibrary(params.driver->library);
    io::StrictMap options = params.driver->Options();
    std::unique_ptr<Device> device = registry.Create(params.driver->name, options);
    options.Finish();
    return device;
  }
  try {
    io::StrictMap none(YAML::Node(YAML::NodeType::Map), "device", io::Source{file.string()});
    return registry.Create(params.device, none);
  } catch (const InvalidSpec& e) {
    throw InvalidSpec(file.string() + ": device: " + e.what());
  }
}

}  // namespace

std::unique_ptr<EncoderDevice> CreateEncoderDevice(const EncoderParams& params,
                                                   const std::filesystem::path& file) {
  return Create(Encoders(), params, file);
}
void RegisterEncoderDevice(const std::string& name, EncoderDeviceFactory factory) {
  Encoders().Register(name, std::move(factory));
}
std::vector<std::string> EncoderDeviceNames() { return Encoders().Names(); }

std::unique_ptr<ActuatorDevice> CreateActuatorDevice(const ActuatorParams& params,
                                                     const std::filesystem::path& file) {
  return Create(Actuators(), params, file);
}
void CheckClockedMode(const ActuatorDevice& device, const ActuatorParams& params, bool realtime,
                      const std::filesystem::path& file) {
  if (device.Clocked() && !realtime)
    throw InvalidSpec(file.string() + ": device " + params.device +
                      " is a DAC on the stage's sample clock: it needs mode: realtime");
}
void RegisterActuatorDevice(const std::string& name, ActuatorDeviceFactory factory) {
  Actuators().Register(name, std::move(factory));
}
std::vector<std::string> ActuatorDeviceNames() { return Actuators().Names(); }

void CheckDriverOptions(const io::DriverSpec& driver, bool encoder) {
  LoadDriverLibrary(driver.library);
  DriverOptionsCheck check;
  {
    std::lock_guard<std::mutex> lock(OptionChecksMutex());
    if (auto it = OptionChecks().find(driver.name); it != OptionChecks().end()) check = it->second;
  }
  io::StrictMap options = driver.Options();
  if (check)
    check(options);
  else if (encoder)
    Encoders().Create(driver.name, options);
  else
    Actuators().Create(driver.name, options);
  options.Finish();
}

std::vector<std::string> LoadDriverLibrary(const std::filesystem::path& library) {
  static std::mutex mutex;
  static std::map<std::filesystem::path, std::vector<std::string>> loaded;  // never unloaded
  std::lock_guard<std::mutex> lock(mutex);
  const std::filesystem::path key = std::filesystem::absolute(library).lexically_normal();
  if (auto it = loaded.find(key); it != loaded.end()) return it->second;
  const std::string where = "driver library " + library.string();
  if (!std::filesystem::exists(library)) throw InvalidSpec(where + " does not exist");
  void* handle = dlopen(key.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw InvalidSpec(where + " cannot be loaded: " + dlerror());
  using AbiFunction = uint32_t (*)();
  using RegisterFunction = void (*)(DriverRegistrar&);
  const auto abi = reinterpret_cast<AbiFunction>(dlsym(handle, "crest_driver_abi_version"));
  const auto add = reinterpret_cast<RegisterFunction>(dlsym(handle, "crest_register_drivers"));
  if (!abi || !add) {
    dlclose(handle);
    throw InvalidSpec(where +
                      " is not a crest driver library (it exports no crest_driver_abi_version and "
                      "crest_register_drivers; see devices/driver_plugin.hpp)");
  }
  if (const uint32_t version = abi(); version != kDriverAbiVersion) {
    dlclose(handle);
    throw InvalidSpec(where + " was built for crest driver ABI version " + std::to_string(version) +
                      "; this crest (" + kVersion + ") has driver ABI version " +
                      std::to_string(kDriverAbiVersion) +
                      ": rebuild the driver against this crest");
  }
  Registrar registrar;
  add(registrar);
  return loaded[key] = registrar.names;
}

}  // namespace crest::components
