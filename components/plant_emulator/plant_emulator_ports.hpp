#pragma once
// The topics plant_emulator publishes and subscribes: its declaration, read by the deploy loader,
// the routing and the launcher (runtime/ports.hpp). README.md beside this file says what each
// carries.

#include "runtime/ports.hpp"

namespace crest::components {

inline const runtime::ComponentDeclaration& PlantEmulatorPorts() {
  static const runtime::ComponentDeclaration d{
      "plant_emulator",
      "the stage: the identified plant with its delay, encoder quantisation, noise and "
      "disturbance; the clock owner",
      {runtime::PortOf<messages::EncoderCounts>()},
      {runtime::PortOf<messages::DriveCommand>()}};
  return d;
}

}  // namespace crest::components
