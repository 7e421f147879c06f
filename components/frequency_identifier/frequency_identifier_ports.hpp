#pragma once
// The topics frequency_identifier publishes and subscribes: its declaration, read by the deploy
// loader, the routing and the launcher (runtime/ports.hpp). README.md beside this file says what
// each carries.

#include "runtime/ports.hpp"

namespace crest::components {

inline const runtime::ComponentDeclaration& FrequencyIdentifierPorts() {
  static const runtime::ComponentDeclaration d{
      "frequency_identifier",
      "excitation plans, and S, T and L estimated from the loop signals",
      {runtime::PortOf<messages::ExcitationPlan>(), runtime::PortOf<messages::FrequencyResponse>()},
      {runtime::PortOf<messages::LoopSignals>()}};
  return d;
}

}  // namespace crest::components
