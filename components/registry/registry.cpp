#include "registry/registry.hpp"

#include "actuator_output/actuator_output.hpp"
#include "common/errors.hpp"
#include "devices/driver_plugin.hpp"
#include "encoder_acquisition/encoder_acquisition.hpp"
#include "frequency_identifier/frequency_identifier.hpp"
#include "io/controller_file.hpp"
#include "io/design_config.hpp"
#include "plant_emulator/plant_emulator.hpp"
#include "reset_controller/reset_controller.hpp"
#include "runtime/host.hpp"

namespace crest::components {

std::unique_ptr<runtime::Component> CreateComponent(const std::string& kind) {
  if (kind == "plant_emulator") return std::make_unique<PlantEmulator>();
  if (kind == "encoder_acquisition") return std::make_unique<EncoderAcquisition>();
  if (kind == "reset_controller") return std::make_unique<ResetController>();
  if (kind == "actuator_output") return std::make_unique<ActuatorOutput>();
  if (kind == "frequency_identifier") return std::make_unique<FrequencyIdentifier>();
  throw InvalidSpec("unknown component kind '" + kind + "'");
}

namespace {

// The device a parameter file names exists: built in, or registered by its driver library (which
// is loaded here, so a library built for another ABI version is refused before anything starts).
template <typename Params>
void CheckDevice(const std::filesystem::path& file, const std::string& kind, const Params& params,
                 std::vector<std::string> (*known)()) {
  if (params.driver) {
    try {
      LoadDriverLibrary(params.driver->library);
    } catch (const InvalidSpec& e) {
      throw InvalidSpec(file.string() + ": driver: " + e.what());
    }
  }
  const std::vector<std::string> names = known();
  if (std::find(names.begin(), names.end(), params.device) != names.end()) return;
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  throw InvalidSpec(
      file.string() +
      (params.driver ? ": driver: " + params.driver->library.string() + " registers no device '"
                     : ": device: '") +
      params.device + "'" + (params.driver ? "" : " is not built into this executable") +
      " (known: " + list + "); components/" + kind + "/README.md says how to add a driver");
}

}  // namespace

void CheckDeployment(const runtime::DeploySpec& spec, bool allow_uncertified) {
  runtime::CheckRunnable(spec);
  for (const auto& [kind, file] : spec.params) {
    if (kind == "plant_emulator")
      components::LoadEmulatorParams(file);
    else if (kind == "encoder_acquisition")
      CheckDevice(file, kind, components::LoadEncoderParams(file), &EncoderDeviceNames);
    else if (kind == "actuator_output")
      CheckDevice(file, kind, components::LoadActuatorParams(file), &ActuatorDeviceNames);
    else if (kind == "frequency_identifier")
      components::LoadIdentifierParams(file);
    else if (kind == "reset_controller") {
      const components::ControllerParams p =
          components::LoadControllerParams(file, spec.sample_rate_hz);
      if (!io::IsCertified(p.controller) && !(allow_uncertified || p.allow_uncertified)) {
        const auto& c = p.controller.certificate;
        throw InvalidSpec(file.string() + ": controller " + p.controller_source +
                          " is not certified (" +
                          (c.is_object() && c.contains("reason") && c["reason"].is_string()
                               ? c["reason"].get<std::string>()
                               : std::string("no certificate")) +
                          "); nothing was started. Use --allow-uncertified to run it anyway.");
      }
    }
  }
}

}  // namespace crest::components
