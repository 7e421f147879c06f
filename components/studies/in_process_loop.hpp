#pragma once
// The whole loop in one process, without any bus: the same cores as the five components, stepped in
// the order the lockstep chain steps them (emulator counts -> encoder -> controller -> actuator ->
// emulator). This is crest simulate, the reference every distributed run is compared against.

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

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
  // D: the command computed from sample k drives the stage over k + D -> k + D + 1, as in the
  // deployment (its stage watchdog trips after deadline_periods misses in a row: in a replay).
  int latency_budget_samples = 0;
  int deadline_periods = 4;
  EmulatorParams emulator;
  EncoderParams encoder;
  ControllerParams controller;
  ActuatorParams actuator;
  std::optional<IdentifierParams> identifier;
};

// A live update requested for sample apply_k: new reset fractions, or a new reference.
struct LiveUpdate {
  uint64_t apply_k = 0;
  messages::ConfigKind kind = messages::ConfigKind::kFractions;
  double gamma = 0.0;  // kFractions
  double p = 1.0;
  std::string reference;  // kReference: its map, one line of YAML (components::ReferenceText)
};

// Parses "K:p=0.25,gamma=0.5" (gamma and p default to the controller's), "K:r=2e-6" (a constant
// reference of 2 um from sample K) or "K:reference={kind: sine, amplitude_m: 1e-6, frequency_hz:
// 20}" (any reference map of the parameter file). Throws InvalidSpec naming the text, and for a
// reference beyond the supervisor's travel.
LiveUpdate ParseLiveUpdate(const std::string& text, const ControllerParams& current,
                           double sample_rate_hz);
// The update as the controller's configuration topic carries it.
messages::ControllerConfig ConfigOf(const LiveUpdate& update, uint32_t config_id);

struct UpdateOutcome {
  bool accepted = false;
  uint64_t applied_at_k = 0;
  std::string reason;
};

// What the stage did at each tick of a realtime run, from its stage record (emulator_record.csv,
// or dac_record.csv of a DAC on the stage's clock; stage/stage_input.hpp): the only part
// of a realtime run that is not determined by its deployment (which ticks missed their command,
// when the safe drive latched), and the value each tick applied (which a replay must reproduce).
struct StageReplay {
  std::string source;
  std::vector<components::StageInput::Kind> kinds;  // tick k's
  std::vector<double> commands;                     // the value tick k applied
};
// Throws InvalidSpec naming the file and line for a missing file or a malformed row.
StageReplay LoadStageReplay(const std::filesystem::path& stage_record);
// The stage record in a run folder: emulator_record.csv or dac_record.csv; InvalidSpec naming the
// folder when it holds neither, or both.
std::filesystem::path StageRecordIn(const std::filesystem::path& run_dir);

// Runs `samples` samples and hands them to sink in order, in blocks of up to kSimulateBlock (one
// call per block: a call per sample would cost a fifth of the loop). Throws InvalidSpec for an
// uncertified controller unless allowed. With a replay, tick k misses its command and latches the
// safe drive exactly where the recorded run's did, and every tick must apply the value the run
// applied (else InvalidSpec naming the tick): at most as many samples as the record has ticks + 1.
inline constexpr size_t kSimulateBlock = 128;
using SampleSink = std::function<void(std::span<const LoopSample>)>;
// Live updates are applied in order, each scheduled once the one before took effect; one outcome
// each (applied_at_k 0 for one not applied within the run).
std::vector<UpdateOutcome> SimulateLoop(const LoopSetup& setup, uint64_t samples,
                                        const std::vector<LiveUpdate>& updates,
                                        bool allow_uncertified, const SampleSink& sink,
                                        const StageReplay* replay = nullptr);

// The in-process loop of a deployment (crest simulate): the same parameter files, the same cores.
// Throws InvalidSpec when the deployment has no plant emulator or lacks one of the loop's parts.
LoopSetup SetupFromDeploy(const runtime::DeploySpec& spec);
// The loop of a deployment as crest identify checks and predicts it before the run: with a plant
// emulator, SetupFromDeploy's; on a stage through drivers (no emulator), the same parts with the
// plant model of the controller's design config standing for the stage (the model the controller
// was designed on: the excitation's drive and motion are checked, and the loop predicted, against
// it). *plant_from says which ("the plant emulator's model (FILE)", "the model of the controller's
// design (FILE): the stage itself is not known before it is measured"). Throws InvalidSpec when
// there is neither an emulator nor a design with a model.
LoopSetup SetupOfStage(const runtime::DeploySpec& spec, std::string* plant_from);
// The loop of a design config alone: its plant in the emulator, the designed and certified
// controller, the default encoder (10 nm) and actuator (16-bit DAC); no reference, no excitation.
LoopSetup SetupFromDesign(const std::filesystem::path& file);

}  // namespace crest::studies
