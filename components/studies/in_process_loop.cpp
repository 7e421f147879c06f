#include "studies/in_process_loop.hpp"

#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "design/controller_design.hpp"
#include "io/design_config.hpp"

namespace crest::studies {

using namespace components;

FractionsUpdate ParseFractionsUpdate(const std::string& text,
                                     const crone::DiscreteController& current) {
  FractionsUpdate u;
  u.gamma = current.gamma;
  u.p = current.p;
  const auto colon = text.find(':');
  auto bad = [&] {
    throw InvalidSpec("--update '" + text + "' must look like K:p=0.25,gamma=0.5");
  };
  if (colon == std::string::npos) bad();
  try {
    size_t used = 0;
    u.apply_k = std::stoull(text.substr(0, colon), &used);
    if (used != colon) bad();
  } catch (const std::exception&) {
    bad();
  }
  std::stringstream rest(text.substr(colon + 1));
  std::string item;
  while (std::getline(rest, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) bad();
    const std::string key = item.substr(0, eq);
    double value = 0.0;
    try {
      value = std::stod(item.substr(eq + 1));
    } catch (const std::exception&) {
      bad();
    }
    if (key == "p")
      u.p = value;
    else if (key == "gamma")
      u.gamma = value;
    else
      bad();
  }
  crone::ValidateResetFractions(u.gamma, u.p, "--update ");
  return u;
}

std::optional<UpdateOutcome> SimulateLoop(const LoopSetup& setup, uint64_t samples,
                                          const std::optional<FractionsUpdate>& update,
                                          bool allow_uncertified, const SampleSink& sink) {
  if (!io::IsCertified(setup.controller.controller) &&
      !(allow_uncertified || setup.controller.allow_uncertified)) {
    throw InvalidSpec(setup.controller.controller_source +
                      ": the controller is not certified; refusing to run it "
                      "(allow uncertified controllers to run it anyway)");
  }
  const double fs = setup.sample_rate_hz;
  EmulatorCore emulator(setup.emulator, fs);
  const EncoderCore encoder(setup.encoder);
  ControllerCore controller(setup.controller, fs);
  ActuatorCore actuator(setup.actuator, fs);
  if (setup.identifier) controller.SetExcitation(ExcitationPlanFor(*setup.identifier, fs, 1));

  std::optional<UpdateOutcome> outcome;
  if (update) {
    const UpdateDecision d =
        DecideFractionsUpdate(setup.controller.controller, controller.current(), update->gamma,
                              update->p, allow_uncertified || setup.controller.allow_uncertified);
    outcome = UpdateOutcome{d.accepted, 0, d.reason};
    if (d.accepted) controller.Schedule(d.next, update->apply_k);
  }
  std::vector<LoopSample> block(kSimulateBlock);
  size_t filled = 0;
  for (uint64_t k = 0; k < samples; ++k) {
    const double y = encoder.Position(emulator.Counts());
    const LoopSample s = controller.Step(k, y);
    messages::Flags<messages::DriveFlag> flags;
    emulator.Step(actuator.Command(s.u, &flags));
    block[filled++] = s;
    if (filled == block.size() || k + 1 == samples) {
      sink(std::span<const LoopSample>(block.data(), filled));
      filled = 0;
      if (outcome && outcome->accepted && outcome->applied_at_k == 0) {
        if (const auto applied = controller.TakeApplied()) outcome->applied_at_k = *applied;
      }
    }
  }
  return outcome;
}

LoopSetup SetupFromDeploy(const runtime::DeploySpec& spec) {
  for (const char* kind :
       {"plant_emulator", "encoder_acquisition", "reset_controller", "actuator_output"}) {
    if (!spec.params.count(kind)) {
      throw InvalidSpec(spec.file.string() + ": crest simulate needs a " + kind +
                        " in the deployment");
    }
  }
  LoopSetup s;
  s.sample_rate_hz = spec.sample_rate_hz;
  s.emulator = LoadEmulatorParams(spec.params.at("plant_emulator"));
  s.encoder = LoadEncoderParams(spec.params.at("encoder_acquisition"));
  s.controller = LoadControllerParams(spec.params.at("reset_controller"), spec.sample_rate_hz);
  s.actuator = LoadActuatorParams(spec.params.at("actuator_output"));
  if (spec.params.count("frequency_identifier") && s.controller.excitation_from_identifier) {
    s.identifier = LoadIdentifierParams(spec.params.at("frequency_identifier"));
  }
  return s;
}

LoopSetup SetupFromDesign(const std::filesystem::path& file) {
  const io::DesignConfig config = io::LoadDesignConfig(file);
  if (!config.plant_model)
    throw InvalidSpec(file.string() + ": the loop needs a plant model (numerator, denominator)");
  LoopSetup s;
  s.sample_rate_hz = config.sample_rate_hz;
  s.emulator.plant = *config.plant_model;
  crone::CertifyOptions certify;
  certify.frequency_domain = false;
  s.controller.controller = design::DesignController(config, certify).file;
  s.controller.controller_source = file.string();
  return s;
}

}  // namespace crest::studies
