#pragma once
// The whole loop in one process, without any bus: the same cores as the five components, stepped in
// the order the lockstep chain steps them (emulator counts -> encoder -> controller -> actuator ->
// emulator). This is crest simulate, the reference every distributed run is compared against.

#include <functional>
#include <optional>
#include <span>
#include <string>

#include "actuator_output/actuator_core.hpp"
#include "encoder_acquisition/encoder_core.hpp"
#include "frequency_identifier/identifier_core.hpp"
#include "plant_emulator/emulator_core.hpp"
#include "reset_controller/controller_core.hpp"
#include "runtime/deploy.hpp"

namespace crest::studies {

using components::ActuatorParams;
using components::ControllerParams;
using components::EmulatorParams;
using components::EncoderParams;
using components::IdentifierParams;
using crone::LoopSample;

struct LoopSetup {
  double sample_rate_hz = 20000.0;
  EmulatorParams emulator;
  EncoderParams encoder;
  ControllerParams controller;
  ActuatorParams actuator;
  std::optional<IdentifierParams> identifier;
};

// A live update of the reset fractions requested for sample apply_k.
struct FractionsUpdate {
  uint64_t apply_k = 0;
  double gamma = 0.0;
  double p = 1.0;
};

// Parses "K:p=0.25,gamma=0.5" (gamma and p default to the controller's).
FractionsUpdate ParseFractionsUpdate(const std::string& text,
                                     const crone::DiscreteController& current);

struct UpdateOutcome {
  bool accepted = false;
  uint64_t applied_at_k = 0;
  std::string reason;
};

// Runs `samples` samples and hands them to sink in order, in blocks of up to kSimulateBlock (one
// call per block: a call per sample would cost a fifth of the loop). Throws InvalidSpec for an
// uncertified controller unless allowed.
inline constexpr size_t kSimulateBlock = 128;
using SampleSink = std::function<void(std::span<const LoopSample>)>;
std::optional<UpdateOutcome> SimulateLoop(const LoopSetup& setup, uint64_t samples,
                                          const std::optional<FractionsUpdate>& update,
                                          bool allow_uncertified, const SampleSink& sink);

// The in-process loop of a deployment (crest simulate): the same parameter files, the same cores.
// Throws InvalidSpec when the deployment has no plant emulator or lacks one of the loop's parts.
LoopSetup SetupFromDeploy(const runtime::DeploySpec& spec);
// The loop of a design config alone: its plant in the emulator, the designed and certified
// controller, the default encoder (10 nm) and actuator (16-bit DAC); no reference, no excitation.
LoopSetup SetupFromDesign(const std::filesystem::path& file);

}  // namespace crest::studies
