// Per-sample cost of the closed loop in one process: what bounds crest simulate (target: 1000x real
// time at 20 kHz, i.e. under 50 ns for a whole sample of plant, encoder, controller and actuator),
// and each core on its own.
//   taskset -c 1 build/tools/bench/bench_loop   (pinned: this VM's two cores differ by ~20 %)
// Linked, as crest is, with the per-sample path link-time optimised (crest_loop_executable).
// The distributed lockstep figures come from `crest bench lockstep deploy/local.yaml`.
#include <benchmark/benchmark.h>

#include "catalog/catalog.hpp"
#include "registry/registry.hpp"
#include "runtime/deploy.hpp"
#include "studies/in_process_loop.hpp"

namespace {

using namespace crest;

const studies::LoopSetup& Local() {
  static const studies::LoopSetup s = studies::SetupFromDeploy(
      runtime::LoadDeploy(CREST_SOURCE_DIR "/deploy/local.yaml", components::CrestCatalog()));
  return s;
}

constexpr uint64_t kSamples = 20000;  // one second at 20 kHz

// deploy/local.yaml in-process: tracking burst, then the stepped-sine identification.
void BM_SimulateLocal(benchmark::State& state) {
  const studies::LoopSetup& s = Local();
  double sum = 0.0;
  for (auto _ : state) {
    studies::SimulateLoop(s, kSamples, {}, false, [&](std::span<const crone::LoopSample> block) {
      for (const crone::LoopSample& x : block) sum += x.u;
    });
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kSamples));
  state.counters["x_real_time"] =
      benchmark::Counter(static_cast<double>(state.iterations() * kSamples) / s.sample_rate_hz,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulateLocal)->Unit(benchmark::kMillisecond);

void BM_ControllerStep(benchmark::State& state) {
  components::ControllerCore c(Local().controller, Local().sample_rate_hz);
  uint64_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.Step(k, 1e-8 * static_cast<double>(k % 7)));
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ControllerStep);

void BM_EmulatorStep(benchmark::State& state) {
  components::EmulatorCore e(Local().emulator, Local().sample_rate_hz);
  for (auto _ : state) {
    benchmark::DoNotOptimize(e.Counts());
    e.Step(0.01);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EmulatorStep);

void BM_ActuatorCommand(benchmark::State& state) {
  components::ActuatorCore a(Local().actuator, Local().sample_rate_hz);
  messages::Flags<messages::DriveFlag> flags;
  double u = 0.0;
  for (auto _ : state) {
    u += 1e-3;
    benchmark::DoNotOptimize(a.Command(u, &flags));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ActuatorCommand);

}  // namespace
