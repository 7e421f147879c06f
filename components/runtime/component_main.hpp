#pragma once
// The main function of a crest-<component> executable: the process of a deploy file that hosts
// one component kind, linked with that component alone.
//
//   crest-<kind> DEPLOY.yaml [--domain D] [--bus B] [--duration-s T] [--run-dir DIR]
//                [--allow-uncertified] [--exit-when-finished]
//
// Exit codes as RunProcess (runtime/host.hpp); 2 as well for bad arguments or a deploy file in
// which no process runs <kind>.

#include <functional>
#include <memory>
#include <string>

#include "runtime/component.hpp"
#include "runtime/ports.hpp"

namespace crest::runtime {

// catalog: every kind the deploy file may name (for routing); make: this executable's component.
// A process that hosts other kinds besides `kind` is refused (run it with crest process instead).
int ComponentMain(const Catalog& catalog, const std::string& kind,
                  const std::function<std::unique_ptr<Component>()>& make, int argc, char** argv);

}  // namespace crest::runtime
