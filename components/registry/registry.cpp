#include "registry/registry.hpp"

#include <optional>

#include "actuator_output/actuator_output.hpp"
#include "common/errors.hpp"
#include "common/format.hpp"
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

// The parts that meet at the stage agree: the actuator's limit within the stage's drive range, one
// safe value, and the controller designed for the delay the loop has (the emulator's plant delay
// plus the latency budget's D periods). controller: the deployment's, loaded once by the caller
// (loading designs and certifies it), or null.
void CheckStageAgrees(const runtime::DeploySpec& spec, const ControllerParams* controller) {
  if (!spec.params.count("plant_emulator")) return;  // hardware: the stage's delay is not known
  const std::filesystem::path& stage_file = spec.params.at("plant_emulator");
  const EmulatorParams stage = LoadEmulatorParams(stage_file);
  if (spec.params.count("actuator_output")) {
    const std::filesystem::path& file = spec.params.at("actuator_output");
    const ActuatorParams a = LoadActuatorParams(file);
    if (a.limit > stage.drive_range)
      throw InvalidSpec(file.string() + ": limit " + FormatNumber(a.limit) +
                        " is beyond the stage's drive_range " + FormatNumber(stage.drive_range) +
                        " (" + stage_file.string() + ")");
    if (a.safe_value != stage.safe_drive)
      throw InvalidSpec(file.string() + ": safe_value " + FormatNumber(a.safe_value) +
                        " differs from the stage's safe_drive " + FormatNumber(stage.safe_drive) +
                        " (" + stage_file.string() + "): a trip must end in one safe value");
  }
  if (!controller) return;
  const std::filesystem::path& file = spec.params.at("reset_controller");
  const ControllerParams& p = *controller;
  if (!p.controller.basis) return;  // no plant model: nothing to compare with
  const double loop_s =
      EmulatedPlant(stage).delay_s() + spec.latency_budget_samples / spec.sample_rate_hz;
  const double designed_s = p.controller.basis->plant.delay_s();
  if (std::abs(loop_s - designed_s) > 1e-12 * std::max(1.0, loop_s) * 1e3) {
    throw NotCertified(file.string() + ": controller " + p.controller_source +
                       " was designed for a total delay of " + FormatNumber(designed_s) +
                       " s, the deployment's loop has " + FormatNumber(loop_s) +
                       " s (the emulator's plant delay " +
                       FormatNumber(EmulatedPlant(stage).delay_s()) + " s in " +
                       stage_file.string() + " plus latency_budget_samples " +
                       std::to_string(spec.latency_budget_samples) + " at " +
                       FormatNumber(spec.sample_rate_hz) + " Hz)");
  }
}

}  // namespace

bool CheckDeployment(const runtime::DeploySpec& spec, bool allow_uncertified) {
  bool uncertified = false;
  runtime::CheckRunnable(spec);
  std::optional<ControllerParams> controller;
  for (const auto& [kind, file] : spec.params) {
    if (kind == "plant_emulator")
      components::LoadEmulatorParams(file);
    else if (kind == "encoder_acquisition")
      CheckDevice(file, kind, components::LoadEncoderParams(file), &EncoderDeviceNames);
    else if (kind == "actuator_output") {
      const ActuatorParams p = components::LoadActuatorParams(file);
      CheckDevice(file, kind, p, &ActuatorDeviceNames);
      // Made (not opened) to ask it: a DAC on the stage's clock needs the stage's clock to run.
      if (spec.mode != transport::Mode::kRealtime)
        CheckClockedMode(*CreateActuatorDevice(p, file), p, false, file);
    } else if (kind == "frequency_identifier")
      components::LoadIdentifierParams(file);
    else if (kind == "reset_controller") {
      const components::ControllerParams& p = controller.emplace(
          components::LoadControllerParams(file, spec.sample_rate_hz, spec.latency_budget_samples));
      if (!io::IsCertified(p.controller) && !(allow_uncertified || p.allow_uncertified)) {
        throw NotCertified(file.string() + ": controller " + p.controller_source +
                           " is not certified (" + io::UncertifiedReason(p.controller) +
                           "); nothing was started. Use --allow-uncertified to run it anyway.");
      }
      uncertified = !io::IsCertified(p.controller);
    }
  }
  CheckStageAgrees(spec, controller ? &*controller : nullptr);
  return uncertified;
}

}  // namespace crest::components
