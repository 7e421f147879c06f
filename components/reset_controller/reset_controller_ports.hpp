#pragma once
// The topics reset_controller publishes and subscribes: its declaration, read by the deploy loader,
// the routing and the launcher (runtime/ports.hpp). README.md beside this file says what each
// carries.

#include "runtime/ports.hpp"

namespace crest::components {

inline const runtime::ComponentDeclaration& ResetControllerPorts() {
  static const runtime::ComponentDeclaration d{
      "reset_controller",
      "the discretised CRONE reset controller, with reference, feedforward and excitation",
      {runtime::PortOf<messages::ControlEffort>(), runtime::PortOf<messages::LoopSignals>(),
       runtime::PortOf<messages::ConfigStatus>()},
      {runtime::PortOf<messages::Position>(), runtime::PortOf<messages::ExcitationPlan>(),
       runtime::PortOf<messages::ControllerConfig>()}};
  return d;
}

}  // namespace crest::components
