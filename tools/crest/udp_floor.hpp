#pragma once
// The raw-UDP floor loop (tools/bench/udp_floor_loop.cpp, crest-udp-floor), as the benchmarks
// that run it beside a deployment find it and lay it out: crest bench realtime (its clocked
// loop) and crest bench lockstep (its lockstep loop).

#include <filesystem>
#include <string>

#include "runtime/deploy.hpp"

namespace crest::cli {

// crest-udp-floor beside this executable (build/tools/ or build/tools/bench/), or InvalidSpec.
std::filesystem::path FloorExecutable();

// The deployment's processes as the floor's roles ("emulator,encoder+controller+actuator,
// identifier" for composed.yaml): the same hops between processes, the rest calls. A role no
// process has runs in a process of its own.
std::string FloorProcesses(const runtime::DeploySpec& spec);

}  // namespace crest::cli
