#pragma once
// The five crest components by kind, and the main function their executables share.

#include <memory>
#include <string>

#include "loop/closed_loop.hpp"
#include "runtime/component.hpp"

namespace crest::components {

std::unique_ptr<runtime::Component> CreateComponent(const std::string& kind);

// Loads every component's parameter file of a deployment with that component's loader and checks
// the controller's certificate (unless uncertified controllers are allowed): everything a process
// would refuse at start-up, refused before any process starts. Throws InvalidSpec.
void CheckDeployment(const runtime::DeploySpec& spec, bool allow_uncertified);

// The in-process loop of a deployment (crest simulate): the same parameter files, the same cores.
// Throws InvalidSpec when the deployment has no plant emulator or lacks one of the loop's parts.
loop::LoopSetup SetupFromDeploy(const runtime::DeploySpec& spec);
// The loop of a design config alone: its plant in the emulator, the designed and certified
// controller, the default encoder (10 nm) and actuator (16-bit DAC); no reference, no excitation.
loop::LoopSetup SetupFromDesign(const std::filesystem::path& file);

}  // namespace crest::components
