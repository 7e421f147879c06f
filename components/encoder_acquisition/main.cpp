// crest-encoder-acquisition: the encoder_acquisition component as a process of its own, linked with
// this component alone. See README.md.
#include "catalog/catalog.hpp"
#include "encoder_acquisition/encoder_acquisition.hpp"
#include "runtime/component_main.hpp"

int main(int argc, char** argv) {
  using crest::components::EncoderAcquisition;
  return crest::runtime::ComponentMain(
      crest::components::CrestCatalog(), "encoder_acquisition",
      [] { return std::make_unique<EncoderAcquisition>(); }, argc, argv);
}
