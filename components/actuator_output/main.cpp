// crest-actuator-output: the actuator_output component as a process of its own. See README.md.
#include "registry/registry.hpp"

int main(int argc, char** argv) { return crest::components::ComponentMain("actuator_output", argc, argv); }
