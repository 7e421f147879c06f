// crest-frequency-identifier: the frequency_identifier component as a process of its own. See README.md.
#include "registry/registry.hpp"

int main(int argc, char** argv) { return crest::components::ComponentMain("frequency_identifier", argc, argv); }
