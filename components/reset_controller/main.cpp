// crest-reset-controller: the reset_controller component as a process of its own, linked with this
// component alone. See README.md.
#include "catalog/catalog.hpp"
#include "reset_controller/reset_controller.hpp"
#include "runtime/component_main.hpp"

int main(int argc, char** argv) {
  using crest::components::ResetController;
  return crest::runtime::ComponentMain(
      crest::components::CrestCatalog(), "reset_controller",
      [] { return std::make_unique<ResetController>(); }, argc, argv);
}
