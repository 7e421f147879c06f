#pragma once
// The five crest components by kind, and the main function their executables share.

#include <memory>
#include <string>

#include "runtime/component.hpp"
#include "runtime/deploy.hpp"

namespace crest::components {

std::unique_ptr<runtime::Component> CreateComponent(const std::string& kind);

// Loads every component's parameter file of a deployment with that component's loader and checks
// the controller's certificate (unless uncertified controllers are allowed): everything a process
// would refuse at start-up, refused before any process starts. Throws InvalidSpec.
// Returns true when the controller is not certified and runs only because that is allowed (the
// run's summary then says it is not ok).
bool CheckDeployment(const runtime::DeploySpec& spec, bool allow_uncertified);

}  // namespace crest::components
