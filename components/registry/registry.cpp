#include "registry/registry.hpp"

#include "actuator_output/actuator_output.hpp"
#include "common/errors.hpp"
#include "encoder_acquisition/encoder_acquisition.hpp"
#include "frequency_identifier/frequency_identifier.hpp"
#include "plant_emulator/plant_emulator.hpp"
#include "reset_controller/reset_controller.hpp"
#include "io/controller_file.hpp"
#include "io/design_config.hpp"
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

void CheckDevice(const std::filesystem::path& file, const std::string& kind, const std::string& device,
                 const std::vector<std::string>& known) {
  if (std::find(known.begin(), known.end(), device) != known.end()) return;
  std::string names;
  for (const std::string& n : known) names += (names.empty() ? "" : ", ") + n;
  throw InvalidSpec(file.string() + ": device: '" + device + "' is not built into this executable (known: " + names +
                    "); components/" + kind + "/README.md says how to add a driver");
}

}  // namespace

void CheckDeployment(const runtime::DeploySpec& spec, bool allow_uncertified) {
  runtime::CheckRunnable(spec);
  for (const auto& [kind, file] : spec.params) {
    if (kind == "plant_emulator") components::LoadEmulatorParams(file);
    else if (kind == "encoder_acquisition") CheckDevice(file, kind, components::LoadEncoderParams(file).device, EncoderDeviceNames());
    else if (kind == "actuator_output") CheckDevice(file, kind, components::LoadActuatorParams(file).device, ActuatorDeviceNames());
    else if (kind == "frequency_identifier") components::LoadIdentifierParams(file);
    else if (kind == "reset_controller") {
      const components::ControllerParams p = components::LoadControllerParams(file, spec.sample_rate_hz);
      if (!io::IsCertified(p.controller) && !(allow_uncertified || p.allow_uncertified)) {
        const auto& c = p.controller.certificate;
        throw InvalidSpec(file.string() + ": controller " + p.controller_source + " is not certified (" +
                          (c.is_object() && c.contains("reason") && c["reason"].is_string() ? c["reason"].get<std::string>()
                                                                                              : std::string("no certificate")) +
                          "); nothing was started. Use --allow-uncertified to run it anyway.");
      }
    }
  }
}

}  // namespace crest::components
