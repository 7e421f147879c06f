// crest-actuator-output: the actuator_output component as a process of its own, linked with this
// component alone. See README.md.
#include "actuator_output/actuator_output.hpp"
#include "catalog/catalog.hpp"
#include "runtime/component_main.hpp"

int main(int argc, char** argv) {
  using crest::components::ActuatorOutput;
  return crest::runtime::ComponentMain(
      crest::components::CrestCatalog(), "actuator_output",
      [] { return std::make_unique<ActuatorOutput>(); }, argc, argv);
}
