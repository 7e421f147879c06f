#pragma once
// The component kinds crest ships, by their declarations: the composition point every crest
// program reads (deploy files may name these kinds and no others). Declarations only: linking this
// brings no component's code.

#include "runtime/ports.hpp"

namespace crest::components {

const runtime::Catalog& CrestCatalog();

}  // namespace crest::components
