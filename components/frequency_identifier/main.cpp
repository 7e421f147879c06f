// crest-frequency-identifier: the frequency_identifier component as a process of its own, linked
// with this component alone. See README.md.
#include "catalog/catalog.hpp"
#include "frequency_identifier/frequency_identifier.hpp"
#include "runtime/component_main.hpp"

int main(int argc, char** argv) {
  using crest::components::FrequencyIdentifier;
  return crest::runtime::ComponentMain(
      crest::components::CrestCatalog(), "frequency_identifier",
      [] { return std::make_unique<FrequencyIdentifier>(); }, argc, argv);
}
