#pragma once
// The whole loop in one process, without any bus: the same cores as the five components, stepped in
// the order the lockstep chain steps them (emulator counts -> encoder -> controller -> actuator ->
// emulator). This is crest simulate, the reference every distributed run is compared against.

#include <functional>
#include <span>
#include <optional>
#include <string>

#include "loop/cores.hpp"
#include "loop/params.hpp"

namespace crest::loop {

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

// The controller's answer to an update: the same decision in the component and in crest simulate.
struct UpdateDecision {
  bool accepted = false;
  std::string reason;                  // why refused
  crone::DiscreteController next;      // the controller to switch to, when accepted
  bool uncertified = false;            // accepted only because uncertified controllers are allowed
};
UpdateDecision DecideFractionsUpdate(const io::ControllerFile& file, const crone::DiscreteController& current,
                                     double gamma, double p, bool allow_uncertified);

// Parses "K:p=0.25,gamma=0.5" (gamma and p default to the controller's).
FractionsUpdate ParseFractionsUpdate(const std::string& text, const crone::DiscreteController& current);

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
                                          const std::optional<FractionsUpdate>& update, bool allow_uncertified,
                                          const SampleSink& sink);

}  // namespace crest::loop
