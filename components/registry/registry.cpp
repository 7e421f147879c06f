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
    if (kind == "plant_emulator") loop::LoadEmulatorParams(file);
    else if (kind == "encoder_acquisition") CheckDevice(file, kind, loop::LoadEncoderParams(file).device, EncoderDeviceNames());
    else if (kind == "actuator_output") CheckDevice(file, kind, loop::LoadActuatorParams(file).device, ActuatorDeviceNames());
    else if (kind == "frequency_identifier") loop::LoadIdentifierParams(file);
    else if (kind == "reset_controller") {
      const loop::ControllerParams p = loop::LoadControllerParams(file, spec.sample_rate_hz);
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

loop::LoopSetup SetupFromDeploy(const runtime::DeploySpec& spec) {
  for (const char* kind : {"plant_emulator", "encoder_acquisition", "reset_controller", "actuator_output"}) {
    if (!spec.params.count(kind)) {
      throw InvalidSpec(spec.file.string() + ": crest simulate needs a " + kind + " in the deployment");
    }
  }
  loop::LoopSetup s;
  s.sample_rate_hz = spec.sample_rate_hz;
  s.emulator = loop::LoadEmulatorParams(spec.params.at("plant_emulator"));
  s.encoder = loop::LoadEncoderParams(spec.params.at("encoder_acquisition"));
  s.controller = loop::LoadControllerParams(spec.params.at("reset_controller"), spec.sample_rate_hz);
  s.actuator = loop::LoadActuatorParams(spec.params.at("actuator_output"));
  if (spec.params.count("frequency_identifier") && s.controller.excitation_from_identifier) {
    s.identifier = loop::LoadIdentifierParams(spec.params.at("frequency_identifier"));
  }
  return s;
}

loop::LoopSetup SetupFromDesign(const std::filesystem::path& file) {
  const io::DesignConfig config = io::LoadDesignConfig(file);
  if (!config.plant_model) throw InvalidSpec(file.string() + ": the loop needs a plant model (numerator, denominator)");
  loop::LoopSetup s;
  s.sample_rate_hz = config.sample_rate_hz;
  s.emulator.plant = *config.plant_model;
  crone::CertifyOptions certify;
  certify.frequency_domain = false;
  s.controller.controller = io::DesignController(config, certify).file;
  s.controller.controller_source = file.string();
  return s;
}

}  // namespace crest::components
