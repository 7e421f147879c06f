#pragma once
// The topics actuator_output publishes and subscribes: its declaration, read by the deploy loader,
// the routing and the launcher (runtime/ports.hpp). README.md beside this file says what each
// carries.

#include "runtime/ports.hpp"

namespace crest::components {

inline const runtime::ComponentDeclaration& ActuatorOutputPorts() {
  static const runtime::ComponentDeclaration d{
      "actuator_output",
      "limits, slew rate and DAC quantisation, and the watchdog's safe value (the sim device "
      "writes drive_command)",
      {runtime::PortOf<messages::DriveCommand>()},
      {runtime::PortOf<messages::ControlEffort>()}};
  return d;
}

}  // namespace crest::components
