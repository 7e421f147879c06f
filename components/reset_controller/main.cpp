// crest-reset-controller: the reset_controller component as a process of its own. See README.md.
#include "registry/registry.hpp"

int main(int argc, char** argv) { return crest::components::ComponentMain("reset_controller", argc, argv); }
