#pragma once
// The topics encoder_acquisition publishes and subscribes: its declaration, read by the deploy
// loader, the routing and the launcher (runtime/ports.hpp). README.md beside this file says what
// each carries.

#include "runtime/ports.hpp"

namespace crest::components {

inline const runtime::ComponentDeclaration& EncoderAcquisitionPorts() {
  static const runtime::ComponentDeclaration d{
      "encoder_acquisition",
      "encoder counts to position in metres (the sim device reads encoder_counts)",
      {runtime::PortOf<messages::Position>()},
      {runtime::PortOf<messages::EncoderCounts>()}};
  return d;
}

}  // namespace crest::components
