// crest-plant-emulator: the plant_emulator component as a process of its own, linked with this
// component alone. See README.md.
#include "catalog/catalog.hpp"
#include "plant_emulator/plant_emulator.hpp"
#include "runtime/component_main.hpp"

int main(int argc, char** argv) {
  using crest::components::PlantEmulator;
  return crest::runtime::ComponentMain(
      crest::components::CrestCatalog(), "plant_emulator",
      [] { return std::make_unique<PlantEmulator>(); }, argc, argv);
}
