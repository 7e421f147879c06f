// crest-plant-emulator: the plant_emulator component as a process of its own. See README.md.
#include "registry/registry.hpp"

int main(int argc, char** argv) { return crest::components::ComponentMain("plant_emulator", argc, argv); }
