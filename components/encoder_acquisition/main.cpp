// crest-encoder-acquisition: the encoder_acquisition component as a process of its own. See README.md.
#include "registry/registry.hpp"

int main(int argc, char** argv) { return crest::components::ComponentMain("encoder_acquisition", argc, argv); }
