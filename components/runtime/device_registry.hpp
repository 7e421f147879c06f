#pragma once
// Device backends by name, for the components that talk to hardware (encoder_acquisition,
// actuator_output). Built-in devices are registered when the registry is first used; drivers add
// theirs with Register before the component is configured.

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "io/strict_yaml.hpp"

namespace crest::runtime {

template <typename Device>
class DeviceRegistry {
 public:
  using Factory = std::function<std::unique_ptr<Device>(io::StrictMap& options)>;

  // what: "encoder device", for messages; built_in: the devices crest ships.
  DeviceRegistry(std::string what, std::map<std::string, Factory> built_in)
      : what_(std::move(what)), factories_(std::move(built_in)) {}

  void Register(const std::string& name, Factory factory) {
    std::lock_guard<std::mutex> lock(mutex_);
    factories_[name] = std::move(factory);
  }
  // Throws InvalidSpec naming the device and the known ones.
  std::unique_ptr<Device> Create(const std::string& name, io::StrictMap& options) const {
    Factory f;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = factories_.find(name);
      if (it != factories_.end()) f = it->second;
    }
    if (!f) throw InvalidSpec(what_ + " '" + name + "' is not built in (known: " + Joined() + ")");
    return f(options);
  }
  std::vector<std::string> Names() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> names;
    for (const auto& [name, f] : factories_) names.push_back(name);
    return names;
  }

 private:
  std::string Joined() const {
    std::string s;
    for (const std::string& n : Names()) s += (s.empty() ? "" : ", ") + n;
    return s;
  }
  std::string what_;
  mutable std::mutex mutex_;
  std::map<std::string, Factory> factories_;
};

}  // namespace crest::runtime
